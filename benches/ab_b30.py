#!/usr/bin/env python3
"""Before/after CPU time of two builds of examples/b30 in one run: ROUNDS
interleaved rounds at rtol 1e-4 and 1e-6 (atol = 1e-3 rtol), CPU time of
each child (os.wait4), medians, and the error of y(200) against REF.json.

    python3 benches/ab_b30.py BEFORE AFTER REF.json [ROUNDS]
"""
import json, os, statistics, subprocess, sys

before, after, reffile = sys.argv[1:4]
rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 5
ref = json.load(open(reffile))["y_final"]
scale = max(abs(v) for v in ref)
bins = {"before": before, "after": after}
cpu, info = {}, {}
for _ in range(rounds):
    for r in ("1e-4", "1e-6"):
        for k, b in bins.items():
            p = subprocess.Popen([b, "--rtol", r, "--atol", f"{1e-3 * float(r):g}"],
                                 stdout=subprocess.PIPE)
            out = p.stdout.read()
            _, status, ru = os.wait4(p.pid, 0)
            if status != 0:
                raise SystemExit(f"{b} failed")
            j = json.loads(out)
            err = max(abs(x - y) for x, y in zip(j["y_final"], ref)) / scale
            cpu.setdefault((k, r), []).append(ru.ru_utime + ru.ru_stime)
            info[(k, r)] = (j["accepted"], j["rejected"], err)
for r in ("1e-4", "1e-6"):
    b, a = (statistics.median(cpu[(k, r)]) for k in ("before", "after"))
    print(f"rtol {r}: before {b:.4f} s {info[('before', r)]}, after {a:.4f} s "
          f"{info[('after', r)]}, before/after {b / a:.3f}")
print("load", open("/proc/loadavg").read().split()[:3])
