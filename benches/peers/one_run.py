#!/usr/bin/env python3
"""B30 at the peers' rtol 1e-6 against stickslip's cheapest rung of equal or
better accuracy, in one run: CPU time of each child process (os.wait4 rusage,
user + system), ROUNDS interleaved rounds (every configuration once per round,
same order), median reported. Prints one JSON line per configuration and a
markdown table (docs/performance.md, "Third round").

    python3 benches/peers/one_run.py REF.json [ROUNDS]

REF.json: a tight reference run of examples/b30 (e.g. `b30 --rtol 1e-11
--atol 1e-14`). Binaries: target/release/examples/b30,
benches/peers/target/release/b30-diffsol, benches/peers/.deps/b30_cvode (as
built by benches/peers/run.sh); a missing peer is left out. Environment:
B30, DIFFSOL, CVODE override those paths; B30_BASE=path adds Rodas4 rungs of
a second (baseline) build of examples/b30, for a lever's before/after ratio
in the same run; CONTROLLERS="predictive pi" adds Rodas4 rungs with those
step-size controllers (`b30 --controller`, same build; their ratio column is
against the default rungs). The diffsol peer runs BDF (the fair peer) and its
two other stiff methods, TR-BDF2 and ESDIRK34, all at rtol 1e-6.
"""
import json, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
B30 = os.environ.get("B30", os.path.join(ROOT, "target/release/examples/b30"))
DIFFSOL = os.environ.get("DIFFSOL", os.path.join(HERE, "target/release/b30-diffsol"))
CVODE = os.environ.get("CVODE", os.path.join(HERE, ".deps/b30_cvode"))
BASE = os.environ.get("B30_BASE")

ref = json.load(open(sys.argv[1]))["y_final"]
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
scale = max(abs(v) for v in ref)

def tol(r):
    return ["--rtol", f"{r:g}", "--atol", f"{1e-3 * r:g}"]

confs = []
for integ, rtols in (("rodas4", (3e-4, 2e-4, 1e-4, 1e-6)), ("rodas5p", (5e-4, 3e-4, 2e-4, 1e-4, 1e-6))):
    for r in rtols:
        confs.append((f"stickslip {integ}", r, [B30, "--integrator", integ] + tol(r)))
for c in os.environ.get("CONTROLLERS", "").split():
    for r in (3e-4, 2e-4, 1e-4):
        confs.append((f"controller {c}, rodas4", r, [B30, "--integrator", "rodas4", "--controller", c] + tol(r)))
if BASE:
    for r in (2e-4, 1e-4, 1e-6):
        confs.append(("baseline rodas4", r, [BASE, "--integrator", "rodas4"] + tol(r)))
if os.path.exists(DIFFSOL):
    confs.append(("diffsol BDF, sparse LU (fair peer)", 1e-6, [DIFFSOL] + tol(1e-6)))
    confs.append(("diffsol TR-BDF2, sparse LU", 1e-6, [DIFFSOL, "--method", "tr_bdf2"] + tol(1e-6)))
    confs.append(("diffsol ESDIRK34, sparse LU", 1e-6, [DIFFSOL, "--method", "esdirk34"] + tol(1e-6)))
if os.path.exists(CVODE):
    confs.append(("CVODE BDF + KLU", 1e-6, [CVODE] + tol(1e-6)))

cpu = {i: [] for i in range(len(confs))}
last = {}
for rnd in range(rounds):
    for i, (name, r, cmd) in enumerate(confs):
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        out = p.stdout.read()
        _, status, ru = os.wait4(p.pid, 0)
        if status != 0:
            print(f"{name} rtol {r:g} failed", file=sys.stderr)
            continue
        cpu[i].append(ru.ru_utime + ru.ru_stime)
        last[i] = json.loads(out)
    print(f"round {rnd + 1}/{rounds} done, load {open('/proc/loadavg').read().split()[:3]}", file=sys.stderr)

rows = []
for i, (name, r, cmd) in enumerate(confs):
    if i not in last:
        continue
    j = last[i]
    err = max(abs(a - b) for a, b in zip(j["y_final"], ref)) / scale
    row = dict(tool=name, rtol=r, cpu_median=statistics.median(cpu[i]), cpu=cpu[i],
               accepted=j["accepted"], rejected=j["rejected"], rhs=j["rhs_evals"], error=err)
    rows.append(row)
    print(json.dumps(row))
ours = [x for x in rows if x["tool"].startswith("stickslip")]
print()
print("| tool | rtol | CPU s (median) | steps | rejected | RHS | error of y(200) | ratio vs cheapest stickslip rung with error ≤ this |")
print("|---|---|---|---|---|---|---|---|")
for x in rows:
    ratio = ""
    if not x["tool"].startswith("stickslip"):
        ok = [o for o in ours if o["error"] <= x["error"]]
        if ok:
            best = min(ok, key=lambda o: o["cpu_median"])
            ratio = f"**{x['cpu_median'] / best['cpu_median']:.1f}** (vs {best['tool'][10:]} {best['rtol']:g})"
    print(f"| {x['tool']} | {x['rtol']:g} | {x['cpu_median']:.3f} | {x['accepted']} | {x['rejected']} | {x['rhs']} | {x['error']:.1e} | {ratio} |")
print(f"\nload average at the end: {open('/proc/loadavg').read().split()[:3]}")
