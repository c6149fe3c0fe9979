"""Choose the scoring weights on the tune half of candidate tables and judge
them on the test half; print each term's effect (the choice with it alone,
and with all the others but it).

    python tools/choice_weights.py results/candidates_everyday.jsonl \
        results/candidates_procedural.jsonl

Each table is ``tools/candidate_table.py``'s: every candidate of every
object with its terms, its check and its trial. A choice ranks an object's
candidates by cost and takes the first whose check passed; the object is
held when that candidate's trial held. Nothing of the test half reaches
the weights. ``--recompute MESH_DIR ...`` measures the terms again with
this code (the trials stay).
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

TERMS = (
    "bulge",
    "hollow",
    "approach_hit",
    "com_arm",
    "load",
    "residual",
    "overhang",
    "rest_rank",
    "fit_score",
    "other_shape",
    "aperture",
)
# Terms that are not lengths: left unscaled in the fit.
COUNTS = ("rest_rank", "fit_score", "overhang", "other_shape")
GRASPS = ("power_sphere", "medium_wrap", "lateral_pinch", "tip_pinch")
# The L2 penalty of the logistic fit (on weights per cm), chosen by a
# two-fold split of the tune halves (``--cv``): fitted on one fold and
# counted on the other, 0.1 and 1 held 90 and 91 of 163, 10 and 100 fewer
# (83, 75); the lighter of the two, one object apart, is kept.
LAM = 0.1
# One model per grasp type (each grasp's terms weighed for it alone), or
# one for all. The two-fold split (``--cv``) held as many with either (91
# of 163 at best); per grasp, the everyday tune half held fewer than the
# registry's order does, the shared model not: one for all.
PER_GRASP = False


def read_tables(paths) -> dict[str, list[dict]]:
    """{object id: its candidate rows} (rows without terms kept, never
    chosen)."""
    objects: dict[str, list[dict]] = defaultdict(list)
    seen = set()
    for p in paths:
        for line in Path(p).read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                key = f"{Path(p).stem}:{r['id']}"
                # A candidate run twice (a table topped up) counts once.
                if (key, r.get("label"), r.get("index")) in seen:
                    continue
                seen.add((key, r.get("label"), r.get("index")))
                objects[key].append(r)
    return objects


def cost_of(row: dict, w: dict) -> float:
    t = row.get("terms")
    if not t:
        return float("inf")
    ww = w.get("by_grasp", {}).get(row["grasp_type"], w)
    c = sum(ww.get(k, 0.0) * t.get(k, 0.0) for k in TERMS)
    return c + w.get("grasp", {}).get(row["grasp_type"], 0.0)


def passes(row: dict) -> bool:
    """The candidate passed its check. A trial "unreachable" failed the
    station's approach clearance, which the pipeline's check now builds
    too (``choice.check``): it counts as a failed check."""
    return (
        row.get("check") == "ok"
        and bool(row.get("terms"))
        and row.get("reason") != "unreachable"
    )


def chosen(rows: list[dict], w: dict) -> dict | None:
    ok = [r for r in rows if passes(r)]
    if not ok:
        return None
    return min(ok, key=lambda r: (cost_of(r, w), r["index"]))


def held(objects: dict, ids, w: dict) -> int:
    return sum(bool((chosen(objects[i], w) or {}).get("success")) for i in ids)


def _features(row: dict, terms=TERMS, grasps=GRASPS) -> list[float]:
    t = row["terms"]
    return [t.get(k, 0.0) for k in terms] + [
        float(row["grasp_type"] == g) for g in grasps
    ]


def _logistic(X, y, s_w, lam: float, iters: int = 100):
    """L2-penalised, sample-weighted logistic regression by Newton steps."""
    import numpy as np

    beta = np.zeros(X.shape[1])
    for _ in range(iters):
        p = 1.0 / (1.0 + np.exp(-X @ beta))
        grad = X.T @ (s_w * (p - y)) + lam * beta
        H = (X.T * (s_w * p * (1 - p))) @ X + lam * np.eye(len(beta))
        step = np.linalg.solve(H, grad)
        beta -= step
        if np.abs(step).max() < 1e-10:
            break
    return beta


def _fit_terms(rows, y, s_w, terms, lam, grasps):
    """(term weights, per-grasp constants) of the logistic model of
    ``rows`` (their grasps among ``grasps``), a term of the wrong sign
    dropped and the rest refitted."""
    import numpy as np

    keep = list(terms)
    while True:
        X = np.array([_features(r, keep, grasps) for r in rows])
        scale = np.array([1.0 if k in COUNTS else 100.0 for k in keep])
        X[:, : len(keep)] *= scale
        beta = _logistic(X, y, s_w, lam)
        wrong = [k for k, b in zip(keep, beta[: len(keep)], strict=True) if b > 0]
        if not wrong:
            break
        keep = [k for k in keep if k not in wrong]
    w = {k: 0.0 for k in TERMS}
    for k, b, s in zip(keep, beta[: len(keep)], scale, strict=True):
        w[k] = float(-s * b)  # per metre (a count: per unit)
    const = {g: float(-b) for g, b in zip(grasps, beta[len(keep) :], strict=True)}
    return w, const


def fit_weights(
    objects: dict,
    tune: list[str],
    terms=TERMS,
    lam: float = LAM,
    per_grasp: bool = PER_GRASP,
) -> dict:
    """The weights of the probability that a candidate holds, fitted on the
    tune half's candidates that passed their check: a logistic regression
    of held on the terms (lengths per cm) and one constant per grasp,
    L2-penalised by ``lam`` (``per_grasp``: one such model per grasp type,
    its terms weighed for that grasp alone); the cost is minus the
    log-odds, so that the cheapest candidate is the likeliest to hold. A
    term whose fitted weight says that more of it helps has no physical
    reason to: it is dropped and the rest refitted."""
    import numpy as np

    keyed = [(k, r) for k in tune for r in objects[k] if passes(r)]
    # Each table (a set of objects) weighs as much as the others in the fit,
    # whatever its size: the choice must suit every kind of object, not the
    # most numerous kind.
    table = [k.split(":")[0] for k, _ in keyed]
    count = {t: table.count(t) for t in set(table)}
    s_all = np.array([len(keyed) / (len(count) * count[t]) for t in table])
    rows = [r for _, r in keyed]
    y_all = np.array([float(bool(r.get("success"))) for r in rows])
    if not per_grasp:
        w, const = _fit_terms(rows, y_all, s_all, terms, lam, GRASPS)
        w["grasp"] = const
        return w
    w = {k: 0.0 for k in TERMS}
    w["grasp"], w["by_grasp"] = {}, {}
    for g in GRASPS:
        i = [j for j, r in enumerate(rows) if r["grasp_type"] == g]
        if not i:
            continue
        wg, const = _fit_terms(
            [rows[j] for j in i], y_all[i], s_all[i], terms, lam, (g,)
        )
        w["by_grasp"][g] = wg
        w["grasp"][g] = const[g]
    return w


def _keyed(labels) -> list[str]:
    seen: dict[str, int] = defaultdict(int)
    out = []
    for label in labels:
        out.append(f"{label}#{seen[label]}")
        seen[label] += 1
    return out


def _recompute(objects: dict, mesh_dirs: list[str]) -> None:
    from drake_vmc.objects.candidates import fit_all, mesh_candidates
    from drake_vmc.objects.choice import measure

    for key, rows in objects.items():
        oid = key.split(":", 1)[1]
        path = next(
            (
                Path(d) / f"{oid}.obj"
                for d in mesh_dirs
                if (Path(d) / f"{oid}.obj").is_file()
            ),
            None,
        )
        if path is None or "index" not in rows[0]:
            continue
        # Matched by label and its occurrence (the side pinch's two frames
        # share one), so that rows outlive a change of the generator.
        fits = fit_all(str(path))
        fitted = fits.whole.kind if fits.whole is not None else None
        # A table's rows are its disposition's candidates, in the rest
        # their seed drew.
        made = mesh_candidates(
            str(path),
            fits,
            disposition=rows[0].get("disposition", "stand"),
            seed=int(rows[0].get("seed", 0)),
        )
        cands = _keyed(c.label for c in made)
        rows_keys = _keyed(r.get("label", "") for r in rows)
        for r, key in zip(rows, rows_keys, strict=True):
            c = made[cands.index(key)] if key in cands else None
            if c is None:
                r["terms"] = None
                continue
            m = measure(str(path), c, mass=r.get("mass"), fitted_kind=fitted)
            r["terms"] = m.terms.to_dict() if m.terms is not None else None


def _cross_validate(objects: dict, tune: list[str]) -> None:
    import hashlib

    def fold(key: str) -> int:
        # By the object's id alone: the folds do not depend on file names.
        oid = key.split(":", 1)[1]
        return hashlib.sha256((oid + "/cv").encode()).digest()[0] % 2

    a = [k for k in tune if fold(k) == 0]
    b = [k for k in tune if fold(k) == 1]
    print(f"| model, L2 penalty | held on the other fold (of {len(a)} + {len(b)}) |")
    print("|---|---|")
    for per_grasp in (False, True):
        for lam in (0.1, 1.0, 10.0, 100.0):
            n = sum(
                held(objects, o, fit_weights(objects, f, lam=lam, per_grasp=per_grasp))
                for f, o in ((a, b), (b, a))
            )
            model = "per grasp" if per_grasp else "shared"
            print(f"| {model}, {lam:g} | {n} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tables", nargs="+")
    ap.add_argument("--recompute", nargs="*", default=None, metavar="MESH_DIR")
    ap.add_argument("--save", default="", help="write the weights as JSON here")
    ap.add_argument(
        "--lam",
        type=float,
        default=LAM,
        help=f"the L2 penalty (default {LAM:g}, the stands' choice; --cv "
        "chooses it for other tables)",
    )
    ap.add_argument(
        "--cv",
        action="store_true",
        help="choose the L2 penalty: fit on one half of the tune half, count "
        "what holds on the other, both ways",
    )
    args = ap.parse_args(argv)
    objects = read_tables(args.tables)
    if args.recompute:
        _recompute(objects, args.recompute)
        # The terms measured again are written back (the trials stay).
        for path in args.tables:
            stem = Path(path).stem
            rows = [
                r for k, rs in objects.items() if k.split(":")[0] == stem for r in rs
            ]
            Path(path).write_text("".join(json.dumps(r) + "\n" for r in rows))
    halves = defaultdict(list)
    for key, rows in objects.items():
        halves[(key.split(":")[0], rows[0].get("split", ""))].append(key)
    tune = [k for (t, s), ids in halves.items() if s == "tune" for k in ids]
    if args.cv:
        _cross_validate(objects, tune)
    w = fit_weights(objects, tune, lam=args.lam)
    zero = {k: 0.0 for k in TERMS}
    variants = {"registry order (no score)": zero, "chosen weights": w}
    for k in TERMS:
        # Its effect: the weights refitted without it.
        variants[f"without {k}"] = fit_weights(
            objects, tune, terms=[t for t in TERMS if t != k], lam=args.lam
        )
    oracle = {key: any(r.get("success") for r in rows) for key, rows in objects.items()}
    cols = sorted(halves)
    print("| choice | " + " | ".join(f"{t} {s}" for t, s in cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for name, ww in variants.items():
        cells = [f"{held(objects, halves[c], ww)}/{len(halves[c])}" for c in cols]
        print(f"| {name} | " + " | ".join(cells) + " |")
    cells = [f"{sum(oracle[i] for i in halves[c])}/{len(halves[c])}" for c in cols]
    print("| any candidate (the bound) | " + " | ".join(cells) + " |")
    print(json.dumps(w))
    if args.save:
        Path(args.save).write_text(json.dumps(w, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
