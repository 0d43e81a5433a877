#!/usr/bin/env python3
"""The robustness table of docs/margins.md from the campaigns of campaigns/robust/.

    for f in smpc smpc-rbf smpc-eso smpc-elm smpc-elm-damped tsmc-linear ppc-bsc-i; do
        hsv campaign campaigns/robust/$f.toml --runs 100 --jobs 2 --out results/robust/$f
    done
    python3 campaigns/robust/summarize.py results/robust

Every campaign has the same seed, so flight i of every method meets the same plant (common random
numbers). Per method: the failure rate (the flight did not complete), and the median and the 95th
percentile over **all** flights of J_tracking = RMSE e_V / 0.0048 ft/s + RMSE e_h / 0.5751 ft
+ 10 (sat_phi + sat_delta_e) (the `tracking` form of the study's cost: flights.csv has no input
rates), of RMSE e_h and of RMSE e_V, a failed flight counting as worse than any completed one
(so a quantile that falls on a failure reads "fails"); and the medians over the flights that every
method completes; and, the flights being paired, an exact McNemar test of each method's failures
against those of the method with the fewest (two-sided binomial p on the discordant pairs, Holm
over the comparisons). Quantiles interpolate between order statistics (numpy's default) when both
neighbours are finite. Standard library only.
"""
import csv
import math
import sys
from pathlib import Path

METHODS = [
    ("smpc", "SMPC"),
    ("smpc-rbf", "SMPC+RBF"),
    ("smpc-eso", "SMPC+ESO"),
    ("smpc-elm", "SMPC+ELM"),
    ("smpc-elm-damped", "SMPC+ELM, damped η_V"),
    ("tsmc-linear", "TSMC, linear zone"),
    ("ppc-bsc-i", "PPC-BSC, integral action"),
]


def quantile(xs, p):
    xs = sorted(xs)
    h = (len(xs) - 1) * p
    lo, hi = math.floor(h), math.ceil(h)
    if math.isinf(xs[hi]) or math.isinf(xs[lo]):
        return math.inf if math.isinf(xs[hi]) and h > lo or math.isinf(xs[lo]) else xs[lo]
    return xs[lo] + (h - lo) * (xs[hi] - xs[lo])


def fmt(x, d=3):
    return "fails" if math.isinf(x) else f"{x:.{d}g}"


def main(root):
    rows = {}
    for mid, label in METHODS:
        with open(Path(root) / mid / "flights.csv") as f:
            rows[mid] = {int(r["index"]): r for r in csv.DictReader(f)}
    n = min(len(r) for r in rows.values())
    ok = lambda r: r["termination"] == "completed"
    common = [i for i in range(n) if all(ok(rows[m][i]) for m, _ in METHODS)]

    def j(r):
        if not ok(r):
            return math.inf
        return (float(r["rmse_e_v_ft_s"]) / 0.0048 + float(r["rmse_e_h_ft"]) / 0.5751
                + 10 * (float(r["sat_phi"]) + float(r["sat_delta_e"])))

    def m(r, k):
        return float(r[k]) if ok(r) else math.inf

    none = [i for i in range(n) if not any(ok(rows[m][i]) for m, _ in METHODS)]
    print(f"{n} flights per method; {len(common)} completed by every method, {len(none)} by none\n")
    print("| method | failure rate | J_tracking median | J_tracking p95 | RMSE e_h median [ft] | RMSE e_h p95 [ft] "
          "| RMSE e_V median [ft/s] | RMSE e_V p95 [ft/s] | J_tracking median, common flights |")
    print("|---|---|---|---|---|---|---|---|---|")
    out = []
    for mid, label in METHODS:
        rs = [rows[mid][i] for i in range(n)]
        fail = sum(not ok(r) for r in rs) / n
        js = [j(r) for r in rs]
        eh = [m(r, "rmse_e_h_ft") for r in rs]
        ev = [m(r, "rmse_e_v_ft_s") for r in rs]
        jc = [j(rows[mid][i]) for i in common]
        out.append((quantile(js, 0.5), label))
        print(f"| {label} | {100 * fail:.0f} % | {fmt(quantile(js, 0.5))} | {fmt(quantile(js, 0.95))} "
              f"| {fmt(quantile(eh, 0.5))} | {fmt(quantile(eh, 0.95))} | {fmt(quantile(ev, 0.5))} "
              f"| {fmt(quantile(ev, 0.95))} | {fmt(quantile(jc, 0.5)) if jc else '–'} |")

    # paired failures against the method with the fewest (exact McNemar, Holm)
    fails = {mid: [not ok(rows[mid][i]) for i in range(n)] for mid, _ in METHODS}
    best = min(fails, key=lambda m: sum(fails[m]))
    label = dict(METHODS)
    tests = []
    for mid, _ in METHODS:
        if mid == best:
            continue
        b = sum(f and not g for f, g in zip(fails[mid], fails[best]))
        c = sum(g and not f for f, g in zip(fails[mid], fails[best]))
        k, m = min(b, c), b + c
        p = min(1.0, 2 * sum(math.comb(m, i) for i in range(k + 1)) / 2**m) if m else 1.0
        tests.append([mid, b, c, p])
    order = sorted(range(len(tests)), key=lambda i: tests[i][3])
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(tests) - rank) * tests[i][3]))
        tests[i].append(running)
    print(f"\nPaired failures against {label[best]} (exact McNemar, Holm over {len(tests)}):\n")
    print(f"| method | fails where {label[best]} completes | completes where {label[best]} fails | p | p (Holm) |")
    print("|---|---|---|---|---|")
    for mid, b, c, p, ph in tests:
        print(f"| {label[mid]} | {b} | {c} | {p:.2g} | {ph:.2g} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/robust")
