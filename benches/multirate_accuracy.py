#!/usr/bin/env python3
"""Work-precision of a steady-state statistic of B30 over [0, T] (issue 16,
docs/performance.md "A converged accuracy measure over [0, 200]"): the mean
power dissipated per contact over [TW, T] (and the RMS blade velocity), by
examples/b30_statistic, for the library's RODAS4 and the library's multirate
RODAS4 (MultirateRodas4) at a ladder of rtols, N = 30, 300, 3000, in one run;
CPU time of each child (os.wait4 rusage), run under `nice -n NICE` (default 10).

    python3 benches/multirate_accuracy.py [T] [TW]

Reference per N: the library's RODAS4 at REF_RTOL (default 1e-10, atol
1e-3 rtol) sampled SUB = 5 times finer than DT for the energy balance;
computed once and cached in REFDIR. LADDER: "N:integrator:rtol,...;..."
entries separated by spaces (default below); atol = 1e-3 rtol throughout.
An integrator "multirate@F" is the multirate step with max_refined = F
(`--mr-max-refined F`; plain "multirate" keeps the default).
ENSEMBLE: "N:perturb:rtol[:seed] ..." extra library runs from a perturbed
initial state (blade 0's displacement + perturb; with a seed every blade's,
`--perturb-all seed`), members of an ensemble. PERTURB_ALL="E:SEED" starts
every run, the references included (cached under their own names), from
the state with every blade's displacement perturbed (`--perturb E
--perturb-all SEED`): the problem whose P̄ does not hang on the roughness
of the integration error, as the start at rest does at N >= 300
(docs/performance.md, "Why the multirate P̄ stalls at N = 3000"). Binary:
target/release/examples/b30_statistic (STAT env var overrides). RAW (default
/tmp/multirate_accuracy.json) keeps every run (without the final states).
"""
import json, os, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
STAT = os.environ.get("STAT", os.path.join(HERE, "..", "target/release/examples/b30_statistic"))
REFDIR = os.environ.get("REFDIR", "/tmp/multirate_accuracy_refs")
T = float(sys.argv[1]) if len(sys.argv) > 1 else 200.0
TW = float(sys.argv[2]) if len(sys.argv) > 2 else 100.0
DT = os.environ.get("DT", "0.25")
REF_RTOL = os.environ.get("REF_RTOL", "1e-10")
# per-N reference tolerance, e.g. "3000:1e-8" (the rtol-1e-10 run at N = 3000 costs too much)
REF_RTOL_N = {int(k): v for k, v in (e.split(":") for e in os.environ.get("REF_RTOL_N", "").split())}
SUB = os.environ.get("SUB", "5")
SUB_N = {int(k): v for k, v in (e.split(":") for e in os.environ.get("SUB_N", "").split())}
RAW = os.environ.get("RAW", "/tmp/multirate_accuracy.json")
NICE = os.environ.get("NICE", "10")
# WAIT_REFS=1: the ladder first, then wait for the references of another invocation
WAIT_REFS = bool(os.environ.get("WAIT_REFS"))
DEFAULT = ("30:rodas4:1e-4,1e-5,1e-6,1e-7,1e-8 30:multirate:1e-4,1e-5,1e-6,1e-7 "
           "300:rodas4:1e-4,1e-5,1e-6,1e-7 300:multirate:1e-4,1e-5,1e-6,1e-7 "
           "3000:rodas4:1e-5,1e-6 3000:multirate:1e-5,1e-6,1e-7")
LADDER = []
for entry in os.environ.get("LADDER", DEFAULT).split():
    n, integ, rtols = entry.split(":")
    LADDER += [(int(n), integ, r) for r in rtols.split(",")]
NS = sorted({n for n, _, _ in LADDER})
ENSEMBLE = [e.split(":") for e in os.environ.get("ENSEMBLE", "").split()]
PERTURB_ALL = os.environ.get("PERTURB_ALL", "")
START = ["--perturb", PERTURB_ALL.split(":")[0], "--perturb-all", PERTURB_ALL.split(":")[1]] if PERTURB_ALL else []
START_TAG = f"_pa{PERTURB_ALL.replace(':', 's')}" if PERTURB_ALL else ""

def load():
    return open("/proc/loadavg").read().split()[:3]

def run_timed(integ, rtol, n, *extra):
    # "multirate@F": the multirate step with MultirateOptions::max_refined = F
    if "@" in integ:
        integ, frac = integ.split("@")
        extra = ("--mr-max-refined", frac, *extra)
    cmd = ["nice", "-n", NICE, STAT, "--integrator", integ, "--n", str(n), "--t-end", f"{T:g}",
           "--window", f"{TW:g}", "--dt", DT, "--rtol", rtol, "--atol", f"{1e-3 * float(rtol):g}", *START, *extra]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    if status != 0:
        raise SystemExit(f"failed: {' '.join(cmd)}")
    return ru.ru_utime + ru.ru_stime, json.loads(out)

def reference(n):
    os.makedirs(REFDIR, exist_ok=True)
    rtol, sub = REF_RTOL_N.get(n, REF_RTOL), SUB_N.get(n, SUB)
    path = os.path.join(REFDIR, f"ref_n{n}_t{T:g}_w{TW:g}_dt{DT}_r{rtol}_sub{sub}{START_TAG}.json")
    while WAIT_REFS and not os.path.exists(path):
        import time
        time.sleep(10)  # computed by another invocation (REF_ONLY=1)
    if not os.path.exists(path):
        cpu, j = run_timed("rodas4", rtol, n, "--sub", sub)
        j["cpu"] = cpu
        with open(path, "w") as f:
            json.dump(j, f)
        print(f"reference N = {n}: {cpu:.1f} s CPU, load {load()}", file=sys.stderr)
    with open(path) as f:
        return json.load(f)

def yerr(y, ref):
    if y is None or ref is None:
        return float("nan")  # a run without its final state (--no-state)
    scale = max(abs(v) for v in ref)
    return max(abs(a - b) for a, b in zip(y, ref)) / scale

if not WAIT_REFS:
    refs = {n: reference(n) for n in NS}
    print(f"references done, load {load()}", file=sys.stderr)
if os.environ.get("REF_ONLY"):
    raise SystemExit(0)
ens = []
for e in ENSEMBLE:
    n, pert, rtol = int(e[0]), e[1], e[2]
    seed = ["--perturb-all", e[3]] if len(e) > 3 else []
    cpu, j = run_timed("rodas4", rtol, n, "--perturb", pert, *seed, "--no-state")
    where = f", every blade, seed {e[3]}" if seed else ""
    ens.append((n, f"{pert} (rtol {rtol}{where})", j))
    print(f"ensemble N = {n} perturb {pert}: {cpu:.1f} s, load {load()}", file=sys.stderr)
rows = []
for n, integ, rtol in LADDER:
    cpu, j = run_timed(integ, rtol, n)
    rows.append((n, integ, rtol, cpu, j))
    print(f"N = {n} {integ} {rtol}: {cpu:.1f} s, load {load()}", file=sys.stderr)
if WAIT_REFS:
    refs = {n: reference(n) for n in NS}
with open(RAW, "w") as f:
    json.dump(dict(refs={n: {k: v for k, v in r.items() if k != "y_final"} for n, r in refs.items()},
                   ensemble=[dict(n=n, perturb=p, run=j) for n, p, j in ens],
                   rows=[dict(n=n, integrator=i, rtol=r, cpu=c,
                              run={k: v for k, v in j.items() if k != "y_final"},
                              y_error=yerr(j.get("y_final"), refs[n].get("y_final")))
                         for n, i, r, c, j in rows]), f)

print("| N | reference | CPU s | P̄ (mean contact dissipation per contact) | s.e. of P̄, time batches | s.e. of P̄, ring blocks | v_rms | s.e. of v² | balance residual (dt grid) | P̄ on the finer grid (sub) | balance residual (fine grid) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for n in NS:
    r = refs[n]
    print(f"| {n} | rodas4 {r['rtol']:g} | {r.get('cpu', float('nan')):.1f} | {r['p_mean']:.6e} | {r['p_sem']:.1e} ({r['p_sem'] / r['p_mean']:.1e} rel) | {r['p_sem_ring']:.1e} ({r['p_sem_ring'] / r['p_mean']:.1e} rel) | "
          f"{r['v_rms']:.6e} | {r['v2_sem']:.1e} ({r['v2_sem'] / r['v2_mean']:.1e} rel) | {r['balance_residual']:.1e} | "
          f"{r.get('p_mean_fine', float('nan')):.6e} ({r['sub']}) | {r.get('balance_residual_fine', float('nan')):.1e} |")
for n, p, j in ens:
    r = refs[n]
    print(f"ensemble N = {n}, perturb {p}: P̄ {j['p_mean']:.6e} (rel. diff {abs(j['p_mean'] - r['p_mean']) / r['p_mean']:.1e}), "
          f"v² {j['v2_mean']:.6e} (rel. diff {abs(j['v2_mean'] - r['v2_mean']) / r['v2_mean']:.1e})")
print()
base = next((c / T / n for n, i, r, c, _ in rows if n == NS[0] and i == "rodas4" and r == "1e-6"), None)
def block_error(j, r):
    """Largest relative error of the ring blocks' P̄ (N/10 contacts each)."""
    return max(abs(a - b) / abs(b) for a, b in zip(j["p_ring_blocks"], r["p_ring_blocks"]))

print("| integrator | rtol | N | CPU s | equivalent global attempts | error of P̄ | block | balance | error / ring s.e. of P̄ | error of v² | error of y(T) | s per unit time per blade | vs library rtol 1e-6 at N = 30 |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for n, integ, rtol, cpu, j in rows:
    r = refs[n]
    ep = abs(j["p_mean"] - r["p_mean"]) / r["p_mean"]
    ev = abs(j["v2_mean"] - r["v2_mean"]) / r["v2_mean"]
    per = cpu / T / n
    rel = f"{per / base:.2f}" if base else "–"
    print(f"| {'rodas4 (library)' if integ == 'rodas4' else integ} | {rtol} | {n} | {cpu:.2f} | {float(j['equivalent_attempts']):.0f} | "
          f"{ep:.1e} | {block_error(j, r):.1e} | {j['balance_residual']:.1e} | {abs(j['p_mean'] - r['p_mean']) / r['p_sem_ring']:.2f} | {ev:.1e} | {yerr(j.get('y_final'), r.get('y_final')):.1e} | {per:.3e} | {rel} |")
print(f"load at the end {load()}", file=sys.stderr)
