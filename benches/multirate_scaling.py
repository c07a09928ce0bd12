#!/usr/bin/env python3
"""Multirate RODAS4 (stickslip::integrate::MultirateRodas4, bench prototype until
it moved into the library) against the global-step RODAS4 (issue 16,
docs/performance.md "N-scaling: the multirate step, built and measured"):
B30 at N = 30, 300, 3000 over t in [0, T], in one run, CPU time of each child
(os.wait4 rusage), the error of y(T) against a tight reference of the
library's RODAS4 (rtol 1e-10, atol 1e-13; computed once per N and cached in
REFDIR), and the ratio series (s per unit time per blade relative to N = 30).

    python3 benches/multirate_scaling.py [T] [ROUNDS]

Configurations: library `rodas4` at rtol 1e-6; `multirate-global` (the
multirate code without refinement, steps clamped to every pulse edge
like the library) at 1e-6; `multirate` at the rtols of MR_RTOLS (default
"1e-6"). ROUNDS runs per entry at N = 30 (median), one at the larger N;
configurations interleaved per N. Binary: target/release/examples/b30 (B30
env var overrides). MR_CONFS: multirate configurations "rtol|extra args"
separated by ";" (default "1e-6|": rtol 1e-6, default settings; e.g.
"1e-6|;1e-5|;1e-6|--mr-threshold 1e300" adds rtol 1e-5 and the pulse edges
alone refined). RAW (default /tmp/multirate_scaling.json) keeps every run.
"""
import json, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
B30 = os.environ.get("B30", os.path.join(HERE, "..", "target/release/examples/b30"))
REFDIR = os.environ.get("REFDIR", "/tmp/multirate_refs")
T = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
NS = [int(n) for n in os.environ.get("NS", "30 300 3000").split()]
RAW = os.environ.get("RAW", "/tmp/multirate_scaling.json")
confs = [("rodas4", "1e-6", ()), ("multirate-global", "1e-6", ())]
for c in os.environ.get("MR_CONFS", "1e-6|").split(";"):
    r, _, extra = c.partition("|")
    confs.append(("multirate", r.strip(), tuple(extra.split())))

def run(integ, rtol, extra, n, atol="1e-9"):
    cmd = [B30, "--integrator", integ, "--n", str(n), "--t-end", f"{T:g}",
           "--rtol", rtol, "--atol", atol, *extra]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    if status != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}")
    return ru.ru_utime + ru.ru_stime, json.loads(out)

def reference(n):
    os.makedirs(REFDIR, exist_ok=True)
    path = os.path.join(REFDIR, f"ref_n{n}_t{T:g}.json")
    if not os.path.exists(path):
        _, j = run("rodas4", "1e-10", (), n, atol="1e-13")
        with open(path, "w") as f:
            json.dump(j, f)
    with open(path) as f:
        return json.load(f)["y_final"]

def error(y, ref):
    scale = max(abs(v) for v in ref)
    return max(abs(a - b) for a, b in zip(y, ref)) / scale

refs = {n: reference(n) for n in NS}
print(f"references done, load {open('/proc/loadavg').read().split()[:3]}", file=sys.stderr)
cpu, last = {}, {}
for n in NS:
    for _ in range(ROUNDS if n == NS[0] else 1):
        for c in confs:
            t, j = run(*c, n)
            cpu.setdefault((c, n), []).append(t)
            last[(c, n)] = j
    print(f"N = {n} done, load {open('/proc/loadavg').read().split()[:3]}", file=sys.stderr)
with open(RAW, "w") as f:
    json.dump([dict(conf=list(c), n=n, cpu=cpu[(c, n)],
                    last={k: v for k, v in last[(c, n)].items() if k != "y_final"},
                    error=error(last[(c, n)]["y_final"], refs[n])) for c in confs for n in NS], f)

print("| integrator | rtol | settings | N | CPU s | global attempts (acc + rej) | local substeps (acc + rej) | cells per local attempt | refined cells / global step | equivalent global attempts | error of y(T) | s per unit time per blade | relative to N = 30 | vs library rodas4, same N |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for c in confs:
    base = None
    for n in NS:
        t = statistics.median(cpu[(c, n)])
        j = last[(c, n)]
        lib = statistics.median(cpu[(confs[0], n)])
        err = error(j["y_final"], refs[n])
        per = t / T / n
        base = base or per
        la, lr = j.get("local_accepted", 0), j.get("local_rejected", 0)
        cells = j.get("local_cell_attempts", 0) / max(la + lr, 1)
        refined = j.get("refined_cells", 0) / max(j["accepted"], 1)
        eq = j.get("equivalent_attempts", j["accepted"] + j["rejected"])
        print(f"| {c[0]} | {c[1]} | {' '.join(c[2])} | {n} | {t:.3f} | {j['accepted'] + j['rejected']} ({j['accepted']} + {j['rejected']}) | "
              f"{la + lr} ({la} + {lr}) | {cells:.1f} | {refined:.2f} | {eq:.0f} | {err:.1e} | {per:.3e} | {per / base:.2f} | {t / lib:.2f} |")
        print(json.dumps(dict(conf=list(c), n=n, cpu=cpu[(c, n)], error=err,
                              last={k: v for k, v in j.items() if k != "y_final"})), file=sys.stderr)
