#!/usr/bin/env python3
"""Cross-validation of the acoustic lip sync's defaults on the dev corpus (issue 13).

usage: scripts/cross_validate_lipsync.py EXE RIG PROFILE CORPUS_DIR [--folds K] [--extra DIR ...] [--more DIR ...]
                                         [--grid default|vowels|speaker|phones|acoustic|recognised|snap|gap|glide|silence|none]
                                         [--jobs N]
                                         [--source acoustic|phonetic|transcript]

Defaults tuned on the whole dev corpus scored much lower on a held-out set before, so the figures
that matter are the held-out ones. The utterances are split into K folds (default 5): an utterance
and its degraded copies (`slt_s02__snr10` is `slt_s02`) stay in one fold, and each source (Festival
`slt`, eSpeak `esp_us`, the human `hum` recordings, each --extra set) is dealt round-robin over the
folds so every fold has some of each. For each fold the grid point (below) with the best objective
on the OTHER folds is chosen and scored on the fold; the held-out row pools those fold scores the
way lipsync_score.py pools files (closure and chatter over phones, open_in_closure, r and vowel_open
over files). The table also gives the committed defaults (PROFILE as it is) and the grid's best
point on all files (dev-all, the optimistic figure).

Objective (declared, not tuned): the five issue targets for the acoustic source, as margins scaled
by how much each metric moves between reasonable settings, and the smallest margin maximised
(the sum breaks ties): all five count together, so no point wins by trading one away.

--extra DIR adds a set scored the same way (e.g. other-language speech from
scripts/espeak_phone_truth.py), part of the folds and of the objective with its own targets
(closure >= 0.80, chatter <= 0.15: the issue's language-independence goal).

--more DIR adds speech in the corpus's own language (US English) to the corpus itself: pooled with it
in the `dev` rows and in the objective, against the source's own targets. Its copies of corpus
utterances (scripts/make_dev_data.py's `hum_cards_001__reverb` is corpus-dev's `hum_cards_001`
perturbed) fall in their original's fold, so nothing leaks.

--source phonetic runs every file with `--lipsync phonetic`, --source transcript with `--transcript`
(each file's truth `text`, as lipsync_score.py --text does); the objective then uses that source's
targets from the issue (the languages' extra targets apply to the acoustic source only: the phone
sources are US English).

Every run is `EXE WAV --rig RIG --profile P -o out.glb` on a copy of PROFILE whose `lipsync` keys are
set to the grid point; scores come from lipsync_score.py's own functions (imported from CORPUS_DIR).
"""
import concurrent.futures
import copy
import glob
import importlib.util
import itertools
import json
import os
import sys
import tempfile

# The grid: few keys, few values each, all physically motivated (docs/scheduler.md "Lip sync").
GRIDS = {
    'default': {
        'lipsync.lingual_burst_db': [6.0, 9.0],
        'lipsync.labial_upper_db': [-12.0, -9.0],
        'lipsync.close_vowel_open': [0.3, 0.45],
    },
    # Vowel height: the F1 anchors of a close and an open vowel (the keys vowel_open moves with; the
    # dev corpus's detected close vowels have F1 medians of 300-420 Hz, its open ones 650-880 Hz).
    'vowels': {
        'lipsync.close_vowel_f1_hz': [300.0, 350.0, 400.0],
        'lipsync.open_vowel_f1_hz': [650.0, 700.0, 800.0],
    },
    # Issue 13's third round: the burst threshold of the new burst measure (high band over the energy
    # below 1.3 kHz) and the speaker normalisation of vowel height (0 = the fixed F1 anchors).
    'speaker': {
        'lipsync.lingual_burst_db': [-6.0, -5.0, -4.0],
        'lipsync.vowel_range_quantile': [0.0, 0.1, 0.2],
        'lipsync.vowel_range_prior': [0.0, 8.0],
    },
    # Formant transitions (locus): a murmur read as /n/ is /m/ when the next vowel's F2 rises at least
    # this many Hz from its onset to its middle (0 = off; docs/scheduler.md "Beyond the dev corpus").
    'locus': {
        'lipsync.labial_f2_rise_hz': [0.0, 25.0, 50.0, 100.0, 150.0, 200.0],
    },
    # The phone sources' own smoothing of their jaw targets (issue 13, phonetic and transcript).
    'phones': {
        'lipsync.phone_smoothing_ms': [4.0, 8.0, 12.0, 16.0, 20.0, 25.0],
    },
    # Issue 13's fourth round: the acoustic source's own jaw smoothing (the paper's 25 ms blurred its
    # closures and vowel heights) and the burst test inside a closure run (40 dB: never lingual).
    'acoustic': {
        'lipsync.acoustic_smoothing_ms': [0.0, 5.0, 10.0, 25.0],
        'lipsync.inside_burst_db': [2.0, 4.0, 6.0, 40.0],
    },
    # The phonetic source's mix of the recognised vowels' heights into the acoustic jaw.
    'recognised': {
        'lipsync.recognised_vowel_weight': [0.0, 0.25, 0.5, 0.75, 1.0],
    },
    # The transcript source's refinement of aligned bilabials by the acoustic closures near them.
    'snap': {
        'lipsync.closure_snap_ms': [0.0, 30.0, 60.0, 100.0, 150.0],
    },
    # The broadband drop that makes a frame a stop closure (dev-tuned at 22 dB, not cross-validated
    # before): noise, reverberation and voicing fill a closure, so beyond the dev corpus its drop is
    # smaller. Tried with --more (the generated English files) and --extra (six languages), not kept:
    # docs/scheduler.md "Beyond the dev corpus".
    'gap': {
        'lipsync.stop_gap_db': [14.0, 16.0, 19.0, 22.0],
    },
    # The phone sources' diphthong offglide: share of the way to the second element's jaw height.
    'glide': {
        'lipsync.diphthong_glide': [0.0, 0.25, 0.5, 0.75, 1.0],
    },
    # The transcript source's use of the acoustic source: its jaw over aligned silence (speech that the
    # alignment of a coded or band-limited copy gave to silence) and its closures near aligned bilabials.
    'silence': {
        'lipsync.heard_in_silence': [0.0, 0.5, 1.0],
        'lipsync.closure_snap_ms': [0.0, 30.0],
    },
    'none': {},
}

# (key, target, direction, scale): margin = direction * (value - target) / scale; per source, the
# issue's table.
SOURCE_TARGETS = {
    'acoustic': [('closure', 0.80, +1, 0.05), ('open_in_closure', 0.12, -1, 0.02), ('chatter', 0.10, -1, 0.03),
                 ('r', 0.65, +1, 0.03), ('vowel_open', 0.30, +1, 0.05)],
    'phonetic': [('closure', 0.90, +1, 0.05), ('open_in_closure', 0.10, -1, 0.02), ('chatter', 0.04, -1, 0.03),
                 ('r', 0.70, +1, 0.03), ('vowel_open', 0.35, +1, 0.05)],
    'transcript': [('closure', 0.95, +1, 0.05), ('open_in_closure', 0.08, -1, 0.02), ('chatter', 0.03, -1, 0.03),
                   ('r', 0.75, +1, 0.03), ('vowel_open', 0.40, +1, 0.05)],
}
TARGETS = SOURCE_TARGETS['acoustic']
EXTRA_TARGETS = [('closure', 0.80, +1, 0.05), ('chatter', 0.15, -1, 0.03)]


def load_scorer(corpus):
    spec = importlib.util.spec_from_file_location('lipsync_score', os.path.join(corpus, 'lipsync_score.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def files_of(directory, label):
    out = []
    for tp in sorted(glob.glob(os.path.join(directory, '*.json'))):
        if tp.endswith('.praat.json') or os.path.basename(tp) == 'score.json':
            continue
        tr = json.load(open(tp, encoding='utf-8'))
        if tr.get('phones'):
            name = os.path.basename(tp)[:-5]
            out.append({'name': name, 'set': label, 'truth': tr, 'wav': tp[:-5] + '.wav',
                        'utterance': name.split('__')[0]})
    return out


def source_of(f):
    return f['set'] if f['set'] != 'dev' else f['utterance'].split('_s')[0].rsplit('_', 1)[0]


def assign_folds(files, k):
    by_source = {}
    for f in files:
        by_source.setdefault(source_of(f), [])
        if f['utterance'] not in by_source[source_of(f)]:
            by_source[source_of(f)].append(f['utterance'])
    fold_of, offset = {}, 0
    for source in sorted(by_source):
        for i, u in enumerate(sorted(by_source[source])):
            fold_of[(source, u)] = (i + offset) % k
        offset += len(by_source[source])  # the next source starts where this one stopped
    for f in files:
        f['fold'] = fold_of[(source_of(f), f['utterance'])]


def pool(rows):
    """lipsync_score.py's pooling: closure and chatter over phones, the others averaged over files."""
    def mean(key):
        v = [r[key] for r in rows if r[key] is not None]
        return sum(v) / len(v) if v else None
    tc = sum(r['closures'] for r in rows)
    to = sum(r['others'] for r in rows)
    return {'files': len(rows), 'closures': tc,
            'closure': sum(r['closed_hits'] for r in rows) / tc if tc else None,
            'open_in_closure': mean('open_in_closure'),
            'chatter': sum(r['others_shut'] for r in rows) / to if to else None,
            'r': mean('r'), 'vowel_open': mean('vowel_open')}


def margins(figures, targets):
    return [d * (figures[key] - t) / s for key, t, d, s in targets if figures.get(key) is not None]


def objective(rows):
    dev = [r for r in rows if r['set'] == 'dev']
    m = margins(pool(dev), TARGETS) if dev else []
    for label in sorted({r['set'] for r in rows} - {'dev'}):
        m += margins(pool([r for r in rows if r['set'] == label]), EXTRA_TARGETS)
    return (min(m), sum(m)) if m else (float('-inf'), float('-inf'))


def set_key(profile, dotted, value):
    node = profile
    parts = dotted.split('.')
    for p in parts[:-1]:
        node = node.setdefault(p, {})
    node[parts[-1]] = value


def main(argv):
    if len(argv) < 4 or argv[0] in ('-h', '--help'):
        print(__doc__.strip())
        return 2
    exe, rig, profile_path, corpus = argv[:4]
    opts = argv[4:]
    def opt(name, default):
        return opts[opts.index(name) + 1] if name in opts else default
    k = int(opt('--folds', '5'))
    jobs = int(opt('--jobs', str(os.cpu_count() or 1)))
    grid = GRIDS[opt('--grid', 'default')]
    source = opt('--source', 'acoustic')
    if source not in SOURCE_TARGETS:
        print('--source must be one of ' + ', '.join(SOURCE_TARGETS), file=sys.stderr)
        return 2
    global TARGETS
    TARGETS = SOURCE_TARGETS[source]
    extras = [opts[i + 1] for i, o in enumerate(opts) if o == '--extra']
    scorer = load_scorer(corpus)
    files = files_of(corpus, 'dev')
    for d in extras:
        files += files_of(d, os.path.basename(os.path.normpath(d)))
    for d in [opts[i + 1] for i, o in enumerate(opts) if o == '--more']:
        files += files_of(d, 'dev')
    assign_folds(files, k)
    base = json.load(open(profile_path, encoding='utf-8'))
    keys = sorted(grid)
    points = [dict(zip(keys, values)) for values in itertools.product(*(grid[x] for x in keys))]
    tmp = tempfile.mkdtemp(prefix='lipsync-cv-')
    profiles = []
    for i, point in enumerate([{}] + points):  # point 0: the committed profile as it is
        p = copy.deepcopy(base)
        for key, value in point.items():
            set_key(p, key, value)
        path = os.path.join(tmp, 'profile_%d.json' % i)
        json.dump(p, open(path, 'w'))
        profiles.append(path)

    def run(job):
        pi, fi = job
        f = files[fi]
        work = os.path.join(tmp, 'run_%d_%d' % (pi, fi))
        os.makedirs(work, exist_ok=True)
        extra = []
        if source == 'phonetic':
            extra = ['--lipsync', 'phonetic']
        elif source == 'transcript':
            text = os.path.join(work, 'transcript.txt')
            open(text, 'w', encoding='utf-8').write(f['truth'].get('text', ''))
            extra = ['--transcript', text]
        pred = scorer.promanim_pred(exe, rig, profiles[pi], f['wav'], work, extra)
        row = scorer.score(f['truth'], pred)
        row['set'] = f['set']
        return pi, fi, row

    rows = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool_exec:
        for pi, fi, row in pool_exec.map(run, [(pi, fi) for pi in range(len(profiles)) for fi in range(len(files))]):
            rows[(pi, fi)] = row

    def figures(pi, subset):
        return pool([rows[(pi, fi)] for fi in subset])

    sets = ['dev'] + sorted({f['set'] for f in files} - {'dev'})
    all_files = list(range(len(files)))
    candidates = list(range(1, len(profiles))) or [0]
    best_all = max(candidates, key=lambda pi: objective([rows[(pi, fi)] for fi in all_files]))
    held_out, chosen = [], []
    for fold in range(k):
        train = [fi for fi in all_files if files[fi]['fold'] != fold]
        test = [fi for fi in all_files if files[fi]['fold'] == fold]
        pi = max(candidates, key=lambda p: objective([rows[(p, fi)] for fi in train]))
        chosen.append((fold, pi, len(test)))
        held_out += [rows[(pi, fi)] for fi in test]

    def line(label, figs):
        cells = ['%-5s' % ('-' if figs[x] is None else '%.3f' % figs[x]) for x in ('closure', 'open_in_closure', 'chatter', 'r', 'vowel_open')]
        return '| %-34s | %5d | %s |' % (label, figs['files'], ' | '.join(cells))

    print('source: %s' % source)
    print('grid: ' + (', '.join('%s in %s' % (x, grid[x]) for x in keys) or 'none (the committed profile only)'))
    print('folds: %d (utterance with its degraded copies in one fold)' % k)
    for fold, pi, n in chosen:
        print('  fold %d (%d files): chose %s' % (fold, n, json.dumps(([{}] + points)[pi])))
    print()
    print('| %-34s | files | closure | open_in_closure | chatter | r | vowel_open |' % 'figures')
    print('|---|---|---|---|---|---|---|')
    for s in sets:
        subset = [fi for fi in all_files if files[fi]['set'] == s]
        print(line('%s, committed profile' % s, figures(0, subset)))
        if points:
            print(line('%s, grid best on all (dev-all)' % s, figures(best_all, subset)))
            print(line('%s, held-out folds' % s, pool([r for r in held_out if r['set'] == s])))
    if points:
        print()
        print('grid best on all files: %s' % json.dumps(points[best_all - 1]))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
