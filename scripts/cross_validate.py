#!/usr/bin/env python3
"""Cross-validated defaults for the speech analysis (issue 15): held-out-fold figures beside the
whole-dev-corpus figures.

usage: scripts/cross_validate.py [--dev DIR] [--gen DIR] [--build DIR] [--folds 5] [--grid full|none]
                                 [--set KEY=VALUE ...] [--json OUT.json] [--keep DIR]

Data: corpus-dev (--dev, default ../shared/corpus-dev) plus the generated data of
scripts/make_dev_data.py (--gen, default ${XDG_CACHE_HOME:-~/.cache}/promanim/dev-data; skipped when
absent). Scored with corpus-dev's own score.py (imported, so the figures are score.py's).

Folds by utterance: an utterance and every perturbed copy or monologue containing it form one group
(the "origin"/"origins" fields of the truth; a monologue joins the groups of all its parts), so no
speech is in a training fold and a held-out fold at once. Groups are dealt round-robin per source
(festival, espeak, human, by each group's original source), so each fold mixes sources and Festival
utterances, the only ones with accent truth, are split across the folds for prominence.
Leave-one-source-out (festival / espeak / human) is run for the vowel-detection keys.

For each fold the declared GRID is re-fitted on the training folds, greedily and one change per
objective: every single change of a default (each key at each of its values, the rest at the
defaults; one analysis of all the data per grid point, cached and shared by the folds) is scored on
the training files, and the best change per objective is taken when it beats the defaults by more
than 0.002 (otherwise the defaults stay: fewer, explainable changes). The fold's choice is then run and
scored on its held-out files. Held-out figures pool every held-out fold's files (micro-averages, like
score.py's TOTAL). Objectives:
  vowel keys:      mean(F1 all, F1 human, F1 degraded) - 0.004 * onset MAE (ms)
  prominence keys: min(P3acc / 0.72, rho / 0.62), minus 1 when accents at 3 < 0.45
  stress keys:     rho (keys of the stress score only, which sets levels 0-2: level-3 precision and
                   accents at 3 do not depend on them)
Values go to promanim through a temporary profile of analysis.* keys (the analysis bench, one process
for all files; the same loader as `promanim --profile`). Run time on the shared 2-core machine
(198 files, 30 distinct analyses for the grid below): ~9 min, ~25 s per analysis of all files (27 s in all,
cold, measured on 2026-12-25); with
--cache and nothing changed, only the scoring (~1 min). `--grid none` scores the defaults only
(held-out = dev+gen then, nothing is fitted).
"""
import argparse
import collections
import hashlib
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# The declared grid: key -> values (the default must be one of them), and which objective fits it.
GRID = collections.OrderedDict([
    ("analysis.filter.low_hz", ([200.0, 250.0, 300.0], "vowel")),
    ("analysis.vowels.min_dip_db", ([0.25, 0.5, 1.0], "vowel")),
    ("analysis.vowels.min_rise_db", ([2.0, 3.0, 4.0], "vowel")),
    ("analysis.vowels.onset_drop_db", ([3.5, 4.5, 5.5], "vowel")),
    ("analysis.vowels.min_voiced_fraction", ([0.3, 0.4, 0.5], "vowel")),
    ("analysis.vowels.max_f0_deviation_st", ([0.0, 12.0, 18.0, 24.0], "vowel")),
    ("analysis.vowels.f0_band_below_db", ([6.0, 12.0, 18.0], "vowel")),
    ("analysis.prominence.level3_k", ([0.45, 0.55, 0.65], "prominence")),
    ("analysis.prominence.broadband_weight", ([1.5, 2.0, 2.5], "prominence")),
    ("analysis.prominence.next_contrast_weight", ([0.5, 1.0, 1.5], "prominence")),
    ("analysis.prominence.pitch_weight", ([0.25, 0.5, 1.0], "prominence")),
    # The accent-score options of issue 15's third round (nucleus_accent_weight 0/0.5/1/2,
    # nucleus_duration and pitch_declination false/true) were in this grid once: no fold chose them, so
    # like per_locution_group and emphasis_weight they left it (five analyses a run); --set KEY=VALUE
    # repeats them (docs/analysis.md "Cross-validation").
    # Stress-score-only keys: they move levels 0-2 and never level 3, so only the rank correlation sees
    # them (the "stress" objective); under the prominence objective's min() they would be invisible
    # whenever level-3 precision is the smaller term.
    ("analysis.prominence.nucleus_weight", ([0.0, 0.5, 1.0, 1.5], "stress")),
    ("analysis.prominence.nucleus_drop_db", ([6.0, 10.0, 15.0], "stress")),
    # (emphasis_weight was in the grid: two folds chose 1.0 and held-out rho fell, docs/analysis.md.)
])

GOALS = [  # (label, metric, source filter, goal, at_least)
    ("vowel F1, all", "f1", None, 0.96, True),
    ("vowel F1, human", "f1", "human", 0.92, True),
    ("vowel F1, degraded", "f1", "degraded", 0.94, True),
    ("onset error, all (ms)", "onset_mae_ms", None, 17.0, False),
    ("onset error, human (ms)", "onset_mae_ms", "human", 22.0, False),
    ("F0 median error (cents)", "f0_median_cents", None, 10.0, False),
    ("F0 gross error rate", "f0_gross_rate", None, 0.01, False),
    ("level 3 on accented", "p3_accented", None, 0.72, True),
    ("accents at 3", "r3_accented", None, 0.45, True),
    ("prominence rank corr.", "prom_spearman", None, 0.62, True),
]


def load_score(dev):
    spec = importlib.util.spec_from_file_location("score", os.path.join(dev, "score.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class Item:
    def __init__(self, name, corpus, gt, pr):
        self.name, self.corpus, self.gt, self.pr = name, corpus, gt, pr
        self.wav = os.path.join(corpus, name + ".wav")
        self.source = gt["source"]
        self.origin_source = gt.get("origin_source", gt["source"])
        self.origins = gt.get("origins") or [gt.get("origin", name.split("__")[0])]
        self.dev = "__" not in name and not gt.get("origins") and os.path.basename(corpus) == "corpus-dev"


def load_items(score, dev, gen):
    items = [Item(n, dev, g, p) for n, g, p in score.load_corpus(dev)]
    for it in items:  # corpus-dev's own degraded copies: origin from the name
        it.dev = True
        if "__" in it.name:
            it.origins = [it.name.split("__")[0]]
            it.origin_source = "festival" if it.name.startswith("slt") else it.origin_source
    if gen and os.path.isdir(gen):
        items += [Item(n, gen, g, p) for n, g, p in score.load_corpus(gen)]
    return items


def groups_of(items):
    """Union-find over origins: an utterance, its copies and the monologues holding it."""
    parent = {}

    def find(x):
        parent.setdefault(x, x)
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for it in items:
        for o in it.origins[1:]:
            parent[find(o)] = find(it.origins[0])
    return {it.name: find(it.origins[0]) for it in items}


def make_folds(items, k):
    grp = groups_of(items)
    by_src = collections.defaultdict(set)
    for it in items:
        by_src[it.origin_source].add(grp[it.name])
    fold_of_group, i = {}, 0
    for src in sorted(by_src):
        for g in sorted(by_src[src]):
            if g not in fold_of_group:
                fold_of_group[g] = i % k
                i += 1
    return [[it.name for it in items if fold_of_group[grp[it.name]] == f] for f in range(k)]


def loso_folds(items):
    # a monologue or copy goes with its original's source; groups never straddle sources here
    return collections.OrderedDict((s, [it.name for it in items if it.origin_source == s])
                                   for s in ("festival", "espeak", "human"))


class Runner:
    def __init__(self, score, items, build, tmp, cache_dir=None):
        self.score, self.items, self.tmp = score, {it.name: it for it in items}, tmp
        self.cache_dir = cache_dir
        self.bench = os.path.join(build, "bench", "promanim_analysis_bench")
        self.promanim = os.path.join(build, "src", "promanim")
        self.cache = {}
        self.runs = 0
        with open(os.path.join(ROOT, "profiles", "reference.json")) as f:
            self.reference = json.load(f)

    def default_of(self, key):
        node = self.reference
        for p in key.split("."):
            node = node.get(p) if isinstance(node, dict) else None
        return node

    def results(self, setting):
        """Per-file score.py results for a setting {key: value} (analysis.* keys over the defaults)."""
        setting = {k: v for k, v in setting.items() if v != self.default_of(k)}  # one run per distinct analysis
        key = json.dumps(setting, sort_keys=True)
        if key in self.cache:
            return self.cache[key]
        binary = self.bench if os.path.exists(self.bench) else self.promanim
        stamp = hashlib.sha1((key + binary + str(os.path.getmtime(binary)) + " ".join(sorted(self.items))).encode()).hexdigest()[:16]
        if self.cache_dir:
            d = os.path.join(self.cache_dir, stamp)
            if os.path.exists(os.path.join(d, "done")):
                res = self._score(os.path.join(d, "out"))
                self.cache[key] = res
                return res
            shutil.rmtree(d, ignore_errors=True)
            os.makedirs(d)
        else:
            d = tempfile.mkdtemp(dir=self.tmp)
        prof = os.path.join(d, "profile.json")
        tree = {}
        for k, v in setting.items():
            node = tree
            parts = k.split(".")
            for p in parts[:-1]:
                node = node.setdefault(p, {})
            node[parts[-1]] = v
        with open(prof, "w") as f:
            json.dump(tree, f)
        out = os.path.join(d, "out")
        wavs = [it.wav for it in self.items.values()]
        if os.path.exists(self.bench):
            r = subprocess.run([self.bench, "--profile", prof, "--out", out] + wavs,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, universal_newlines=True)
            if r.returncode != 0:
                sys.exit("cross_validate.py: analysis failed for %s: %s" % (key, r.stderr.strip()[:2000]))
        else:
            os.makedirs(out)
            for w in wavs:
                o = os.path.join(out, os.path.basename(w)[:-4] + ".json")
                subprocess.run([self.promanim, "analyze", w, "-o", o, "--profile", prof, "-q"], check=True)
        res = self._score(out)
        if self.cache_dir:
            open(os.path.join(d, "done"), "w").close()
        else:
            shutil.rmtree(d, ignore_errors=True)
        self.cache[key] = res
        self.runs += 1
        return res

    def _score(self, out):
        res = {}
        for name, it in self.items.items():
            cands, _ = self.score.load_candidate(out, name)
            res[name] = self.score.score_file(it.gt, it.pr, cands, self.score.TOL, "either")
        return res

    def summary(self, res, names, source=None):
        rs = [res[n] for n in names if source is None or self.items[n].source == source]
        return self.score.summarize(rs) if rs else None


def objective(runner, res, names, kind):
    s = runner.summary(res, names)
    if kind == "vowel":
        f1s = [x["f1"] for x in (s, runner.summary(res, names, "human"), runner.summary(res, names, "degraded"))
               if x is not None and x["f1"] is not None]
        return sum(f1s) / len(f1s) - 0.004 * (s["onset_mae_ms"] or 0.0)
    p3, rho, r3 = s["p3_accented"], s["prom_spearman"], s["r3_accented"]
    if kind == "stress":
        return -9.0 if rho is None else rho
    if p3 is None or rho is None:
        return -9.0
    return min(p3 / 0.72, rho / 0.62) - (1.0 if (r3 or 0.0) < 0.45 else 0.0)


def fit(runner, train, grid, base, margin=0.002):
    """Greedy, one change per objective: every single change of the grid (each key at each value, the
    rest at the defaults; cached runs shared by all folds) is scored on the training files, and the
    best one per objective is taken when it beats the defaults by more than `margin` (ties and small
    gains keep the default: fewer, explainable changes). Keys are not combined coordinate-wise: their
    effects interact (a lower band edge and a higher rise threshold each help alone and hurt together,
    measured: held-out F1 0.952 against 0.961 for the defaults)."""
    chosen = dict(base)
    for kind in ("vowel", "prominence", "stress"):
        keys = [k for k, (vals, kd) in grid.items() if kd == kind]
        if not keys:
            continue
        best = (objective(runner, runner.results(base), train, kind) + margin, None, None)
        for key in keys:
            for v in grid[key][0]:
                s = dict(base)
                s[key] = v
                j = objective(runner, runner.results(s), train, kind)
                if j > best[0]:
                    best = (j, key, v)
        if best[1] is not None:
            chosen[best[1]] = best[2]
    return chosen


def pooled(runner, assignments):
    """assignments: [(setting, held-out names)] -> merged per-file results."""
    res = {}
    for setting, names in assignments:
        r = runner.results(setting)
        for n in names:
            res[n] = r[n]
    return res


def figures(runner, res, names):
    out = {}
    for label, metric, src, goal, at_least in GOALS:
        s = runner.summary(res, names, src)
        out[label] = None if s is None else s[metric]
    return out


def fmt(x, label):
    if x is None:
        return "-"
    if "(ms)" in label or "(cents)" in label:
        return "%.1f" % x
    return "%.3f" % x


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    ap.add_argument("--dev", default=os.path.normpath(os.path.join(ROOT, "..", "shared", "corpus-dev")))
    ap.add_argument("--gen", default=os.path.join(cache, "promanim", "dev-data"))
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--grid", choices=("full", "none"), default="full")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a default for every run (e.g. analysis.vowels.onset_drop_db=4)")
    ap.add_argument("--json", help="write the table and the chosen values per fold here")
    ap.add_argument("--cache", help="keep each setting's analysis output here and reuse it when the binary, "
                    "the setting and the file list are the same (reruns score only)")
    a = ap.parse_args()
    if not os.path.isdir(a.dev):
        a.dev = "/work/shared/corpus-dev"
    t0 = time.time()
    score = load_score(a.dev)
    items = load_items(score, a.dev, a.gen)
    names = [it.name for it in items]
    dev_names = [it.name for it in items if it.dev]
    base = {}
    for kv in a.set:
        k, v = kv.split("=", 1)
        base[k] = json.loads(v)
    grid = GRID if a.grid == "full" else collections.OrderedDict()
    tmp = tempfile.mkdtemp(prefix="promanim-xval-")
    try:
        runner = Runner(score, items, a.build, tmp, a.cache)
        default_res = runner.results(base)
        folds = make_folds(items, a.folds)
        chosen_per_fold, assignments = [], []
        for f, held in enumerate(folds):
            train = [n for n in names if n not in set(held)]
            c = fit(runner, train, grid, base)
            chosen_per_fold.append(c)
            assignments.append((c, held))
        held_res = pooled(runner, assignments)
        vowel_grid = collections.OrderedDict((k, v) for k, v in grid.items() if v[1] == "vowel")
        loso = loso_folds(items)
        loso_assign, loso_chosen = [], {}
        for src, held in loso.items():
            train = [n for n in names if n not in set(held)]
            c = fit(runner, train, vowel_grid, base)
            loso_chosen[src] = c
            loso_assign.append((c, held))
        loso_res = pooled(runner, loso_assign)
        cols = [("dev-all (defaults)", figures(runner, default_res, dev_names)),
                ("dev+gen (defaults)", figures(runner, default_res, names)),
                ("held-out folds", figures(runner, held_res, names)),
                ("leave-source-out", figures(runner, loso_res, names))]
        print("%d files (%d corpus-dev, %d generated), %d folds; sizes %s" % (
            len(names), len(dev_names), len(names) - len(dev_names), a.folds, [len(x) for x in folds]))
        hdr = "| metric | " + " | ".join(c[0] for c in cols) + " | goal |"
        print(hdr)
        print("|" + "---|" * (len(cols) + 2))
        for label, metric, src, goal, at_least in GOALS:
            vals = []
            for cname, fig in cols:
                if cname == "leave-source-out" and not (metric in ("f1", "onset_mae_ms")):
                    vals.append("")
                else:
                    vals.append(fmt(fig[label], label))
            print("| %s | %s | %s %s |" % (label, " | ".join(vals), ">=" if at_least else "<=", goal))
        print()
        by_src = {}
        for src in ("espeak", "festival", "human", "degraded"):
            s = runner.summary(held_res, names, src)
            by_src[src] = s
        print("held-out per source: " + "; ".join("%s F1 %s onset %s ms" % (k, fmt(v["f1"], ""), fmt(v["onset_mae_ms"], "(ms)"))
                                                  for k, v in by_src.items() if v))
        langs = [n for n in names if n.startswith("lang_")]
        if langs:  # language independence (issue 15): espeak-ng speech in six other languages
            per = collections.OrderedDict()
            for n in sorted(langs):
                per.setdefault(n.split("_")[1], []).append(n)
            print("espeak-ng, six other languages (%d files), vowel F1: defaults %.3f, held-out folds %.3f; %s" % (
                len(langs), runner.summary(default_res, langs)["f1"], runner.summary(held_res, langs)["f1"],
                " ".join("%s %.3f" % (k, runner.summary(held_res, v)["f1"]) for k, v in per.items())))
        if grid:
            print("chosen per fold (training folds' best single change; = keeps the default):")
            for key in grid:
                print("  %-44s default %-6s folds %s  leave-source-out %s" % (
                    key, runner.default_of(key), [c.get(key, "=") for c in chosen_per_fold],
                    [loso_chosen[s].get(key, "=") for s in loso_chosen] if key in vowel_grid else "-"))
        el = time.time() - t0
        print("%d analysis runs over %d files, %.0f s" % (runner.runs, len(names), el))
        if a.json:
            with open(a.json, "w") as f:
                json.dump({"columns": {c: fig for c, fig in cols}, "folds": chosen_per_fold,
                           "leave_source_out": loso_chosen, "seconds": el}, f, indent=1)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
