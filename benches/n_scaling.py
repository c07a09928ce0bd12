#!/usr/bin/env python3
"""N-scaling of B30 (docs/performance.md, "N-scaling"): time per unit
simulated time per blade at N = 30, 300, 3000 over t in [0, T] (rtol 1e-6,
atol 1e-9, the example's defaults), CPU time of each child process
(os.wait4 rusage, user + system), in one run. Runs Rodas4 and Rodas5P, each
with the chain-form Jacobian (default) and with `--jacobian blocks` (the
block store path), interleaved; ROUNDS runs per entry at N = 30 (median),
one at the larger N.

    python3 benches/n_scaling.py [T] [ROUNDS]

Binary: target/release/examples/b30 (B30 env var overrides).
CONTROLLERS="predictive pi" adds Rodas4 (chain form) with those step-size
controllers (`b30 --controller`).
"""
import json, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
B30 = os.environ.get("B30", os.path.join(HERE, "..", "target/release/examples/b30"))
T = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
NS = (30, 300, 3000)
confs = [(i, j, "standard") for i in ("rodas4", "rodas5p") for j in ("chain", "blocks")]
confs += [("rodas4", "chain", c) for c in os.environ.get("CONTROLLERS", "").split()]

def run(integ, jac, ctrl, n):
    cmd = [B30, "--integrator", integ, "--jacobian", jac, "--n", str(n),
           "--t-end", f"{T:g}", "--no-state", "--controller", ctrl]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    if status != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}")
    return ru.ru_utime + ru.ru_stime, json.loads(out)

cpu, last = {}, {}
for n in NS:
    for _ in range(ROUNDS if n == NS[0] else 1):
        for c in confs:
            t, j = run(*c, n)
            cpu.setdefault((c, n), []).append(t)
            last[(c, n)] = j
    print(f"N = {n} done, load {open('/proc/loadavg').read().split()[:3]}", file=sys.stderr)

print("| integrator | Jacobian | controller | N | CPU s | attempts (accepted + rejected) | µs per attempt per blade | s per unit time per blade | relative to N = 30 |")
print("|---|---|---|---|---|---|---|---|---|")
for c in confs:
    base = None
    for n in NS:
        t = statistics.median(cpu[(c, n)])
        j = last[(c, n)]
        att = j["accepted"] + j["rejected"]
        per = t / T / n
        base = base or per
        print(f"| {c[0]} | {c[1]} | {c[2]} | {n} | {t:.3f} | {att} ({j['accepted']} + {j['rejected']}) | "
              f"{1e6 * t / att / n:.3f} | {per:.3e} | {per / base:.2f} |")
        print(json.dumps(dict(integrator=c[0], jacobian=c[1], controller=c[2], n=n, cpu=cpu[(c, n)],
                              accepted=j["accepted"], rejected=j["rejected"])), file=sys.stderr)
