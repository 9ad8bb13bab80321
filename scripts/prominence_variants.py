#!/usr/bin/env python3
"""Variants of the combined prominence promoter, measured by cross_validate.py's folds without a rebuild.

usage: scripts/prominence_variants.py [--tags DIR] [--build DIR] [--dev DIR] [--gen DIR] VARIANT ...

A Python copy of tag_prominence.cpp's combined promoter (it reproduces the C++ levels, hence the
figures, of the default run) re-computes every vowel's level from one run's tags (the per-vowel
features of `promanim_analysis_bench --out DIR`, default: a fresh run of the defaults into a
temporary folder), and each VARIANT (a JSON object of the options below, '{}' = the defaults) is
treated as the new default: cross_validate.py's five folds re-fit the declared prominence and stress
keys of the grid around it (level3_k, broadband / next / pitch weights; nucleus_weight) on the
training folds and score the held-out ones. Prints held-out, dev-all and dev+gen figures (level 3 on
accented / accents at 3 / rank correlation) and each fold's choice. Only the promoter changes: the
vowels, and so the vowel figures, are the run's.

Options (docs/analysis.md "Prominence" names the terms): weights B (broadband), N (next contrast), P
(pitch), D (duration), Q (previous contrast, stress only), U (nucleus, stress only), thresholds l1 l2 l3;
UA nucleus energy in the accent score; dur "vowel" | "nucleus" (the nucleus span's length);
pitch "vowel" | "nucleus" (F0 max over the nucleus) | "decl" | "nucleus_decl" (F0 max, of the vowel or
the nucleus, above the tone unit's declination line through its vowels' F0 minima); pctx (pitch
neighbours); nsrc "mean" | "broadband" | "nucleus" (the level the next contrast compares); bsrc "vowel" |
"nucleus" (the B feature's energy); H (HNR weight); TL (a penalty for a tone unit's last vowel);
F1B (the broadband energy less this share of its within-file regression on log F1: intrinsic level);
FA1, FA2 (level 3 at l3 - FA1 for a tone unit's first candidate, l3 + FA2 after it); EA, EAL (spectral
emphasis in the accent score, utterance z / against the neighbour each side; the tags carry emphasis_db
only from a run with analysis.prominence.emphasis_weight > 0: --emphasis runs the bench so, the levels
are re-computed here anyway); stress-score-only
weights SNN (nucleus minus the next nucleus), SDN (nucleus duration), SQN (nucleus minus the previous
nucleus), SPA (F0 max, utterance z), SD (vowel duration), SH (HNR).
"""
import argparse
import collections
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import cross_validate as cv  # noqa: E402

DEFAULTS = dict(B=2.0, N=1.0, P=0.5, D=0.25, Q=1.0, U=1.0, l1=-0.2, l2=0.3, l3=0.55, UA=0.0, H=0.0, TL=0.0,
                F1B=0.0, FA1=0.0, FA2=0.0, EA=0.0, EAL=0.0, SNN=0.0, SDN=0.0, SQN=0.0, SPA=0.0, SD=0.0, SH=0.0,
                dur="vowel", pitch="vowel", pctx=3, nsrc="mean", bsrc="vowel")
# cross_validate.py's declared prominence and stress keys, in this script's names
GRID = collections.OrderedDict([
    ("l3", ([0.45, 0.55, 0.65], "prominence")),
    ("B", ([1.5, 2.0, 2.5], "prominence")),
    ("N", ([0.5, 1.0, 1.5], "prominence")),
    ("P", ([0.25, 0.5, 1.0], "prominence")),
    ("U", ([0.0, 0.5, 1.0, 1.5], "stress")),
])


def st(hz):
    return 12.0 * math.log2(hz / 100.0)


def median(a):
    a = sorted(a)
    m = len(a) // 2
    return a[m] if len(a) % 2 else 0.5 * (a[m] + a[m - 1])


def robust_z(x):
    """tag_prominence.cpp's robust_z: median and 1.4826 MAD, SD when MAD is 0, 0 without spread."""
    pres = [v for v in x if v is not None]
    if not pres:
        return [0.0] * len(x)
    c = median(pres)
    d = 0.0
    if len(pres) >= 2:
        d = 1.4826 * median([abs(v - c) for v in pres])
        if d <= 0:
            m = sum(pres) / len(pres)
            d = math.sqrt(sum((v - m) ** 2 for v in pres) / (len(pres) - 1))
    if not d > 1e-9 * max(1.0, abs(c)):
        return [0.0] * len(x)
    return [0.0 if v is None else (v - c) / d for v in x]


def local(x, half):
    out, n = [], len(x)
    for i in range(n):
        if x[i] is None or half <= 0:
            out.append(x[i])
            continue
        nb = [x[j] for j in range(max(0, i - half), min(n, i + half + 1)) if j != i and x[j] is not None]
        out.append(x[i] - sum(nb) / len(nb) if nb else 0.0)
    return out


def step(x, s):
    n = len(x)
    return [x[i] - x[i + s] if 0 <= i + s < n and x[i] is not None and x[i + s] is not None else None for i in range(n)]


def line_fit(pts):
    """(slope, intercept) of the least-squares line; flat at the mean with fewer than 3 points."""
    c = len(pts)
    t, y = sum(p[0] for p in pts), sum(p[1] for p in pts)
    tt, ty = sum(p[0] ** 2 for p in pts), sum(p[0] * p[1] for p in pts)
    den = c * tt - t * t
    if c >= 3 and den > 1e-12 * c * c:
        slope = (c * ty - t * y) / den
        return slope, (y - slope * t) / c
    return 0.0, y / c


def declination(vs, nucleus):
    out, b = [None] * len(vs), 0
    while b < len(vs):
        e = b + 1
        while e < len(vs) and vs[e]["tone_unit"] == vs[b]["tone_unit"]:
            e += 1
        pts = [(v["peak"], st(v["f0_min_hz"])) for v in vs[b:e] if v.get("f0_min_hz")]
        if pts:
            slope, icpt = line_fit(pts)
            for i in range(b, e):
                f = (vs[i].get("nucleus_f0_max_hz") if nucleus else None) or vs[i].get("f0_max_hz")
                if f:
                    out[i] = st(f) - (icpt + slope * vs[i]["peak"])
        b = e
    return out


def f1_resid(vs, x, share):
    pts = [(math.log2(v["f1_hz"]), x[i]) for i, v in enumerate(vs) if v.get("f1_hz")]
    if len(pts) < 3:
        return x
    slope, _ = line_fit(pts)
    mt = sum(p[0] for p in pts) / len(pts)
    return [x[i] - share * slope * (math.log2(v["f1_hz"]) - mt) if v.get("f1_hz") else x[i] for i, v in enumerate(vs)]


def levels(vs, s):
    n = len(vs)
    nspan = [math.log(max(1e-3, v["nucleus_offset"] - v["nucleus_onset"])) for v in vs]
    bb = [v["broadband_db"] for v in vs]
    nu = [v["nucleus_db"] for v in vs]
    mean = [v["intensity_mean_db"] for v in vs]
    if s["F1B"]:
        bb = f1_resid(vs, bb, s["F1B"])
    dur = nspan if s["dur"] == "nucleus" else [math.log(max(1e-3, v["duration"])) for v in vs]
    if s["pitch"] in ("vowel", "nucleus"):
        key = "nucleus_f0_max_hz" if s["pitch"] == "nucleus" else "f0_max_hz"
        pf = local([st(v.get(key) or v["f0_max_hz"]) if v.get("f0_max_hz") else None for v in vs], s["pctx"])
    else:
        pf = declination(vs, s["pitch"] == "nucleus_decl")
    zd = robust_z(local(dur, 1))
    acc_terms = [(s["B"], robust_z(bb if s["bsrc"] == "vowel" else nu)),
                 (s["N"], robust_z(step({"mean": mean, "broadband": bb, "nucleus": nu}[s["nsrc"]], 1))),
                 (s["D"], zd), (s["P"], robust_z(pf)), (s["UA"], robust_z(nu)),
                 (s["H"], robust_z([v.get("hnr_db") for v in vs]))]
    if s["EA"] or s["EAL"]:
        em = [v.get("emphasis_db") for v in vs]
        acc_terms += [(s["EA"], robust_z(em)), (s["EAL"], robust_z(local(em, 1)))]
    stress_terms = [(s["Q"], robust_z(step(bb, -1))), (s["U"], robust_z(nu)), (s["SNN"], robust_z(step(nu, 1))),
                    (s["SDN"], robust_z(local(nspan, 1))), (s["SQN"], robust_z(step(nu, -1))),
                    (s["SPA"], robust_z([st(v["f0_max_hz"]) if v.get("f0_max_hz") else None for v in vs])),
                    (s["SD"], zd), (s["SH"], robust_z([v.get("hnr_db") for v in vs]))]
    w = sum(t[0] for t in acc_terms)
    ws = w + sum(t[0] for t in stress_terms)
    out, first_done = [], set()
    for i in range(n):
        a = sum(wt * z[i] for wt, z in acc_terms)
        last = i + 1 == n or vs[i + 1]["tone_unit"] != vs[i]["tone_unit"]
        acc = (a - (s["TL"] if last else 0.0)) / w if w > 0 else 0.0
        stv = (a + sum(wt * z[i] for wt, z in stress_terms)) / ws if ws > 0 else 0.0
        tu = vs[i]["tone_unit"]
        if s["FA1"] or s["FA2"]:
            if tu not in first_done:
                is3 = acc > s["l3"] - s["FA1"]
                if is3:
                    first_done.add(tu)
            else:
                is3 = acc > s["l3"] + s["FA2"]
        else:
            is3 = acc > s["l3"]
        out.append(3 if is3 else (1 if stv > s["l1"] else 0) + (1 if stv > s["l2"] else 0))
    return out


class VariantRunner:
    """cross_validate.Runner's interface (results, summary, default_of) over re-computed levels."""

    def __init__(self, score, items, tags):
        self.score, self.items = score, {it.name: it for it in items}
        self.cache, self.runs, self.tags, self.cands = {}, 0, {}, {}
        for name in self.items:
            with open(os.path.join(tags, name + ".json")) as f:
                self.tags[name] = json.load(f)["vowels"]
            self.cands[name], _ = score.load_candidate(tags, name)

    def default_of(self, key):
        return self.base.get(key, DEFAULTS.get(key))

    def results(self, setting):
        s = dict(DEFAULTS)
        s.update(setting)
        key = json.dumps(s, sort_keys=True)
        if key not in self.cache:
            res = {}
            for name, it in self.items.items():
                cands = [dict(c, prominence=lv) for c, lv in zip(self.cands[name], levels(self.tags[name], s))]
                res[name] = self.score.score_file(it.gt, it.pr, cands, self.score.TOL, "either")
            self.cache[key] = res
            self.runs += 1
        return self.cache[key]

    summary = cv.Runner.summary


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    ap.add_argument("--tags", help="tags of a default run (promanim_analysis_bench --out DIR on every file)")
    ap.add_argument("--build", default=os.path.join(cv.ROOT, "build"))
    ap.add_argument("--dev", default="/work/shared/corpus-dev")
    ap.add_argument("--gen", default=os.path.join(cache, "promanim", "dev-data"))
    ap.add_argument("--emphasis", action="store_true", help="measure emphasis_db in the bench run (EA, EAL)")
    ap.add_argument("variants", nargs="*", default=["{}"])
    a = ap.parse_args()
    score = cv.load_score(a.dev)
    items = cv.load_items(score, a.dev, a.gen)
    tmp = None
    if not a.tags:
        tmp = tempfile.mkdtemp(prefix="promanim-variants-")
        a.tags = os.path.join(tmp, "out")
        prof = []
        if a.emphasis:
            prof = ["--profile", os.path.join(tmp, "profile.json")]
            with open(prof[1], "w") as f:
                json.dump({"analysis": {"prominence": {"emphasis_weight": 0.001}}}, f)
        subprocess.run([os.path.join(a.build, "bench", "promanim_analysis_bench")] + prof + ["--out", a.tags] +
                       [it.wav for it in items], check=True, stdout=subprocess.DEVNULL)
    try:
        runner = VariantRunner(score, items, a.tags)
        names = [it.name for it in items]
        dev_names = [it.name for it in items if it.dev]
        folds = cv.make_folds(items, 5)
        keys = ("level 3 on accented", "accents at 3", "prominence rank corr.")
        for text in a.variants:
            base = json.loads(text)
            runner.base = base
            assign, chosen = [], []
            for held in folds:
                hs = set(held)
                c = cv.fit(runner, [n for n in names if n not in hs], GRID, base)
                chosen.append({k: v for k, v in c.items() if base.get(k, DEFAULTS.get(k)) != v})
                assign.append((c, held))
            fig = [cv.figures(runner, r, ns) for r, ns in ((cv.pooled(runner, assign), names),
                                                           (runner.results(base), dev_names),
                                                           (runner.results(base), names))]
            print("%-34s held-out %s  dev-all %s  dev+gen %s  folds %s" % (
                text, *("/".join("%.3f" % f[k] for k in keys) for f in fig), chosen))
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
