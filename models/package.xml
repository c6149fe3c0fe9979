<?xml version="1.0"?>
<package format="2">
  <name>drake_vmc</name>
  <version>0.1.0</version>
  <description>Drake-native Shadow Dexterous Hand (E3M5, right) and UR10e models and grasp scenes for drake_vmc.</description>
  <maintainer email="drake-vmc@example.com">drake_vmc developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
