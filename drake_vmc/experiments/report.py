"""Figures and tables of sweep results, as the published evaluation shows
them.

``write_report(records, out_dir)`` groups the records by experiment kind and
writes what it finds: E1 (size) as the published Fig. 5, object size against
the interval of success of each planning size; E2 (pose) as Fig. 6, success
against the perturbation per axis and planning size, with the range all
three sizes hold shaded; E3 (params) and E4 (VMC against the static-pose
baseline, paired case by case) as tables; E5 (meshes) as a table and a
picture grid of each mesh with its fitted primitive. Also ``summary.md`` with every
number, and ``summary.json`` with the metrics.

Intervals (our reading of the published figures): a plan's interval of
success is the run of consecutive held objects of the object set around its
exact match (empty when the exact match fails); a pose axis's tolerated
range is the run of held magnitudes from 0 outward in each direction.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from drake_vmc.experiments.report_figures import (
    GRASP_ORDER,
    SHAPE,
    fig_meshes,
    fig_pose,
    fig_size,
    is_held,
    plan_size,
)
from drake_vmc.experiments.specs import OBJECT_SET


def _kind(r: dict) -> str:
    if r.get("mesh"):
        return "meshes"
    if r.get("param"):
        return "params"
    if r.get("axis"):
        return "pose"
    return "size"


def _mean(values) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def size_intervals(records: list[dict]) -> dict:
    """E1 metrics per plan: the success interval around the exact match
    (m; None when the exact match fails) and whether the object set is
    covered per grasp type."""
    by_plan = defaultdict(dict)
    for r in records:
        by_plan[(r["grasp_type"], r["plan_size"])][round(r["object_size"], 6)] = (
            is_held(r)
        )
    plans = {}
    for (g, name), res in sorted(by_plan.items()):
        sizes = sorted(res)
        own = round(plan_size(name), 6)
        lo = hi = None
        if res.get(own):
            k = sizes.index(own)
            i = j = k
            while i > 0 and res[sizes[i - 1]]:
                i -= 1
            while j < len(sizes) - 1 and res[sizes[j + 1]]:
                j += 1
            lo, hi = sizes[i], sizes[j]
        plans[name] = dict(
            grasp_type=g,
            plan_size_m=own,
            interval_m=[lo, hi] if lo is not None else None,
            below_m=(own - lo) if lo is not None else None,
            above_m=(hi - own) if hi is not None else None,
            held=sum(res.values()),
            tried=len(res),
            results={str(s): res[s] for s in sizes},
        )
    cover = {}
    for g in GRASP_ORDER:
        shape = SHAPE[g]
        tried = [p for p in plans.values() if p["grasp_type"] == g]
        if not tried:
            continue
        held = set()
        for p in tried:
            held |= {float(s) for s, ok in p["results"].items() if ok}
        objs = [round(s, 6) for s in OBJECT_SET[shape]]
        seen = set()
        for p in tried:
            seen |= {float(s) for s in p["results"]}
        cover[g] = dict(
            covered=[s for s in objs if s in held],
            uncovered=[s for s in objs if s in seen and s not in held],
            untried=[s for s in objs if s not in seen],
        )
    return dict(plans=plans, coverage=cover)


def pose_ranges(records: list[dict]) -> dict:
    """E2 metrics per grasp type and axis: each plan's tolerated range
    [-, +] (m or deg) and the range all its plans share."""
    res = defaultdict(dict)
    for r in records:
        res[(r["grasp_type"], r["axis"], r["plan_size"])][r["magnitude"]] = is_held(r)
    out = defaultdict(dict)
    for (g, axis, name), m in sorted(res.items()):
        neg = sorted((k for k in m if k < 0), reverse=True)
        pos = sorted(k for k in m if k > 0)
        reach = []
        for side in (neg, pos):
            r = 0.0
            for k in side:
                if not m[k]:
                    break
                r = k
            reach.append(r)
        out[g].setdefault(axis, {})[name] = dict(
            range=reach, held=sum(m.values()), tried=len(m)
        )
    for axes in out.values():
        for plans in axes.values():
            shared = [
                max(p["range"][0] for p in plans.values()),
                min(p["range"][1] for p in plans.values()),
            ]
            plans["shared"] = dict(range=shared)
    return {g: dict(a) for g, a in out.items()}


def params_table(records: list[dict]) -> dict:
    """E3: per parameter and factor, failures over the objects tried, mean
    slip (m) and tilt (deg)."""
    rows = defaultdict(list)
    for r in records:
        rows[(r["param"], r["factor"])].append(r)
    table = {}
    for (p, f), rs in sorted(rows.items()):
        table[f"{p} x{f:g}"] = dict(
            param=p,
            factor=f,
            failures=sum(not is_held(r) for r in rs),
            failed=[r["plan_size"] for r in rs if not is_held(r)],
            tried=len(rs),
            mean_slip_m=_mean(r.get("slip_m") for r in rs),
            mean_tilt_deg=_mean(r.get("tilt_deg") for r in rs),
        )
    return dict(rows=table, failures=sum(v["failures"] for v in table.values()))


def meshes_table(records: list[dict]) -> dict:
    """E5: success overall, by fitted primitive and by failure reason; the
    procedurally generated abstract shapes (``*random*``, ``pr_*``) apart
    from the everyday objects, and each group's tune and test halves when
    the records carry them."""
    rows = []
    for r in sorted(records, key=lambda r: r["id"]):
        name = Path(r["mesh"]).stem
        rows.append(
            dict(
                collision=r.get("mesh_collision", "mesh"),
                object=name,
                abstract="random" in name or name.startswith("pr_"),
                split=r.get("split", ""),
                fitted=r.get("fitted_kind", ""),
                size_m=r.get("fitted_size_m"),
                grasp=r.get("grasp_type", ""),
                held=is_held(r),
                reason=r.get("reason") or "error",
                presented=r.get("presented", ""),
                slip_m=r.get("slip_m"),
                detail=(r.get("detail") or r.get("error") or "")[:120],
            )
        )
    out = {}
    groups = []
    for c in ("mesh", "hull"):
        sel = [x for x in rows if x["collision"] == c]
        suffix = "" if c == "mesh" else " (hull)"
        for name, part in (
            ("everyday", [x for x in sel if not x["abstract"]]),
            ("abstract", [x for x in sel if x["abstract"]]),
        ):
            groups.append((name + suffix, part))
            # The tune and test halves (``specs.split_of``), when recorded.
            for half in ("tune", "test"):
                if any(x["split"] for x in part):
                    groups.append(
                        (
                            f"{name} {half}{suffix}",
                            [x for x in part if x["split"] == half],
                        )
                    )
    for group, sel in groups:
        by_kind = defaultdict(lambda: [0, 0])
        reasons = defaultdict(int)
        for x in sel:
            by_kind[x["fitted"] or "no fit"][0] += x["held"]
            by_kind[x["fitted"] or "no fit"][1] += 1
            reasons[x["reason"]] += 1
        out[group] = dict(
            held=sum(x["held"] for x in sel),
            tried=len(sel),
            by_fitted=dict(by_kind),
            reasons=dict(reasons),
        )
    out["objects"] = rows
    return out


def _case(r: dict) -> tuple:
    return (
        r["grasp_type"],
        r["plan_size"],
        r["object_kind"],
        round(r["object_size"], 6),
        r.get("axis", ""),
        r.get("magnitude", 0.0),
    )


def baseline_table(records: list[dict]) -> dict:
    """E4: VMC against the baseline on the cases both ran, per grasp type
    and case group (size, or the pose axis): success and mean tilt."""
    by_method = defaultdict(dict)
    for r in records:
        if r.get("param"):
            continue
        by_method[r["method"]][_case(r)] = r
    vmc, base = by_method.get("vmc", {}), by_method.get("baseline", {})
    common = sorted(set(vmc) & set(base))
    groups = defaultdict(list)
    for c in common:
        groups[(c[0], c[4] or "size")].append(c)
    rows = {}
    for (g, what), cases in sorted(groups.items()):
        row = dict(grasp_type=g, cases=what, trials=len(cases))
        for name, src in (("vmc", vmc), ("baseline", base)):
            rs = [src[c] for c in cases]
            row[f"{name}_success"] = sum(is_held(r) for r in rs)
            row[f"{name}_mean_tilt_deg"] = _mean(
                r.get("tilt_deg") for r in rs if is_held(r)
            )
        rows[f"{g} {what}"] = row
    total = dict(
        trials=len(common),
        vmc_success=sum(is_held(vmc[c]) for c in common),
        baseline_success=sum(is_held(base[c]) for c in common),
    )
    return dict(rows=rows, total=total)


def _cm(v) -> str:
    return "-" if v is None else f"{v * 100:.2f}"


def _e1_section(records: list[dict], out: Path) -> tuple[dict, list[str]]:
    """E1: the size intervals, their figure and table."""
    md: list[str] = []
    m = size_intervals(records)
    fig_size(m, records, out / "e1_size.png")
    md += [
        "",
        "## E1 size robustness",
        "",
        "![E1](e1_size.png)",
        "",
        "| plan | held/tried | interval (cm) | below (cm) | above (cm) |",
        "|---|---|---|---|---|",
    ]
    for name, p in m["plans"].items():
        iv = p["interval_m"]
        text = f"{_cm(iv[0])}-{_cm(iv[1])}" if iv else "none"
        md.append(
            f"| {name} | {p['held']}/{p['tried']} | {text} | "
            f"{_cm(p['below_m'])} | {_cm(p['above_m'])} |"
        )
    md.append("")
    for g, c in m["coverage"].items():
        un = ", ".join(f"{s * 100:g}" for s in c["uncovered"])
        un = f"{un} cm" if un else "none"
        n = len(c["covered"]) + len(c["uncovered"])
        line = (
            f"- {g}: {len(c['covered'])} of the {n} objects tried held by "
            f"some plan; not held: {un}"
        )
        if c["untried"]:
            line += f" ({len(c['untried'])} of the set not tried)"
        md.append(line)
    return m, md


def _e2_section(records: list[dict], out: Path) -> tuple[dict, list[str]]:
    """E2: the pose ranges, their figure and table."""
    md: list[str] = []
    m = pose_ranges(records)
    fig_pose(records, m, out / "e2_pose.png")
    md += [
        "",
        "## E2 pose robustness",
        "",
        "![E2](e2_pose.png)",
        "",
        "Tolerated range from 0 outward (cm, or deg for rotations).",
        "",
        "| grasp | axis | "
        + " | ".join(["plan 1", "plan 2", "plan 3"])
        + " | shared |",
        "|---|---|---|---|---|---|",
    ]
    for g, axes in m.items():
        for axis, plans in axes.items():
            scale = 1 if axis.startswith("r") else 100
            cells = []
            for name in sorted(
                (n for n in plans if n != "shared"), key=lambda n: plan_size(n)
            ):
                lo, hi = plans[name]["range"]
                cells.append(f"{name}: {lo * scale:+g}..{hi * scale:+g}")
            while len(cells) < 3:
                cells.append("-")
            lo, hi = plans["shared"]["range"]
            md.append(
                f"| {g} | {axis} | "
                + " | ".join(cells)
                + f" | {lo * scale:+g}..{hi * scale:+g} |"
            )
    return m, md


def _e3_section(records: list[dict], out: Path) -> tuple[dict, list[str]]:
    """E3: the parameter table."""
    md: list[str] = []
    m = params_table(records)
    md += [
        "",
        "## E3 parameter sensitivity",
        "",
        f"{m['failures']} failures in total.",
        "",
        "| change | failures/tried | failed | mean slip (mm) | mean tilt (deg) |",
        "|---|---|---|---|---|",
    ]
    for key, row in m["rows"].items():
        slip = row["mean_slip_m"]
        tilt = row["mean_tilt_deg"]
        md.append(
            f"| {key} | {row['failures']}/{row['tried']} | "
            f"{', '.join(row['failed']) or '-'} | "
            f"{'-' if slip is None else f'{slip * 1e3:.1f}'} | "
            f"{'-' if tilt is None else f'{tilt:.0f}'} |"
        )
    return m, md


def _e5_section(
    records: list[dict], out: Path, name: str = "e5_everyday"
) -> tuple[dict, list[str]]:
    """A mesh experiment (E5, ``name``): its table and picture grid."""
    md: list[str] = []
    m = meshes_table(records)
    title = "E5 everyday objects" if name == "e5_everyday" else f"E5 meshes: {name}"
    # A record without "choice" was presented by the fixed rules.
    scored = any(r.get("choice") for r in records)
    how = (
        "the grasp chosen among scored candidates, drake_vmc.objects.choice"
        if scored
        else "presented by the fixed rules, drake_vmc.objects.presentation"
    )
    md += ["", f"## {title} ({how})", ""]
    if fig_meshes(records, out / f"{name}.png"):
        md += [f"![{name}]({name}.png)", ""]
    for group in [k for k in m if k != "objects"]:
        g = m[group]
        if not g["tried"]:
            continue
        kinds_txt = ", ".join(
            f"{k} {h}/{n}" for k, (h, n) in sorted(g["by_fitted"].items())
        )
        why = ", ".join(f"{k} {v}" for k, v in sorted(g["reasons"].items()))
        md.append(
            f"- {group}: held {g['held']} of {g['tried']} "
            f"({100 * g['held'] / g['tried']:.0f} %); by fitted primitive: "
            f"{kinds_txt}; outcomes: {why}"
        )
    md += [
        "",
        "| object | collision | fitted | size (cm) | presented | grasp | outcome "
        "| slip (mm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for x in m["objects"]:
        size = "-" if x["size_m"] is None else f"{x['size_m'] * 100:.2f}"
        slip = "-" if x["slip_m"] is None else f"{x['slip_m'] * 1e3:.1f}"
        md.append(
            f"| {x['object']} | {x['collision']} | {x['fitted'] or '-'} | {size} | "
            f"{x['presented'] or '-'} | {x['grasp'] or '-'} | {x['reason']} "
            f"| {slip} |"
        )
    return m, md


def _e4_section(records: list[dict], out: Path) -> tuple[dict, list[str]]:
    """E4: VMC against the baseline."""
    md: list[str] = []
    m = baseline_table(records)
    md += [
        "",
        "## E4 VMC against the static-pose baseline",
        "",
        f"On the {m['total']['trials']} cases both ran: VMC held "
        f"{m['total']['vmc_success']}, the baseline "
        f"{m['total']['baseline_success']}.",
        "",
        "| grasp | cases | trials | VMC held | baseline held | VMC tilt (deg) "
        "| baseline tilt (deg) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in m["rows"].values():
        vt, bt = row["vmc_mean_tilt_deg"], row["baseline_mean_tilt_deg"]
        md.append(
            f"| {row['grasp_type']} | {row['cases']} | {row['trials']} | "
            f"{row['vmc_success']} | {row['baseline_success']} | "
            f"{'-' if vt is None else f'{vt:.0f}'} | "
            f"{'-' if bt is None else f'{bt:.0f}'} |"
        )
    return m, md


def write_report(records: list[dict], out_dir: str | Path) -> dict:
    """Writes the figures, ``summary.md`` and ``summary.json`` of
    ``records`` into ``out_dir``; returns the metrics. Raises ValueError on
    an empty record list."""
    if not records:
        raise ValueError("report: no records (is the results file empty?)")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    vmc = [r for r in records if r.get("method", "vmc") == "vmc"]
    kinds = defaultdict(list)
    for r in vmc:
        kinds[_kind(r)].append(r)
    metrics: dict = dict(
        trials=len(records),
        errors=[dict(id=r["id"], error=r["error"]) for r in records if r.get("error")],
    )
    md = ["# Sweep report", "", f"{len(records)} records."]
    sections = [
        ("e1", kinds["size"], _e1_section),
        ("e2", kinds["pose"], _e2_section),
        ("e3", kinds["params"], _e3_section),
        (
            "e4",
            records if any(r.get("method") == "baseline" for r in records) else [],
            _e4_section,
        ),
    ]
    # Each mesh experiment apart (E5's everyday set, the procedural shapes).
    by_experiment = defaultdict(list)
    for r in kinds["meshes"]:
        by_experiment[r.get("experiment", "e5_everyday")].append(r)
    for name, rs in sorted(by_experiment.items()):
        key = "e5" if name == "e5_everyday" or len(by_experiment) == 1 else name
        sections.insert(
            -1, (key, rs, lambda rs, out, name=name: _e5_section(rs, out, name))
        )
    for key, rs, section in sections:
        if rs:
            metrics[key], lines = section(rs, out)
            md += lines
    if metrics["errors"]:
        md += ["", "## Trials that raised", ""]
        md += [f"- {e['id']}: {e['error']}" for e in metrics["errors"]]
    (out / "summary.md").write_text("\n".join(md) + "\n")
    (out / "summary.json").write_text(json.dumps(metrics, indent=1))
    return metrics
