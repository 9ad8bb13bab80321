#!/usr/bin/env python3
"""Makes more varied development speech, with truth, OUTSIDE the repository (issue 15).

usage: scripts/make_dev_data.py [OUT_DIR] [--corpus DIR] [--no-praat] [--jobs N] [--parts perturb,espeak,festival,mono]

OUT_DIR defaults to ${XDG_CACHE_HOME:-~/.cache}/promanim/dev-data. Every file gets the corpus-dev
truth format (NAME.wav, NAME.json, NAME.praat.json, a manifest.tsv line), so
`python3 ../shared/corpus-dev/score.py CANDIDATES OUT_DIR` scores it. Made from (standard library,
sox, espeak-ng's library, Praat, Festival when installed):

- perturbed copies of corpus-dev's human recordings (and two of each synthetic utterance), named
  ORIGINAL__VARIANT with "origin" = ORIGINAL in the truth: tempo 0.85 / 1.15 (sox tempo keeps pitch;
  every truth time is divided by the factor), pitch -3 / +3 semitones (times unchanged), room reverb
  (times unchanged: the tail is after each vowel), telephone band (300-3400 Hz, 8 kHz), MP3 16 kbit/s
  and Vorbis at its lowest quality (decoded back to WAV; the codec's delay is measured on an impulse
  and cut, so the truth stays), white / pink / brown noise at 10-20 dB SNR (whole-file RMS);
- new espeak-ng speech (other English voices and rates; six other languages: de fr es it pt pl),
  truth from the synthesizer's own phoneme events, as corpus-dev made its espeak truth: a vowel runs
  from its phoneme's start to the next phoneme's start (libespeak-ng, phoneme events);
- new Festival speech when `festival` is installed (voices kal, kd, slt HTS): truth from Festival's
  Segment relation, stress and ToBI accents from its Syllable and Intonation relations, as corpus-dev;
- monologues: three to five utterances of one source concatenated with 0.4-0.9 s pauses, truth
  offset; "origins" lists every utterance, which the cross-validation keeps in one fold.

Praat (`praat`) makes NAME.praat.json: its pitch (ac) with corpus-dev's settings, mean F0 over each
true vowel, on the file as written. Perturbation noise is seeded (sox -R), so reruns give the same
files. Runs in about two minutes on two cores.
"""
import argparse
import concurrent.futures
import copy
import ctypes
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import wave

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CORPUS = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "corpus-dev"))
if not os.path.isdir(DEFAULT_CORPUS):
    DEFAULT_CORPUS = "/work/shared/corpus-dev"

# ------------------------------------------------------------------ texts (not in corpus-dev)
ENGLISH = [
    "The small boat drifted slowly toward the rocky shore.",
    "Please bring your notebook and a pencil to the meeting.",
    "Nobody expected the concert to be cancelled so late.",
    "My brother repairs old bicycles in his garage on weekends.",
    "A cold wind was blowing across the empty market square.",
    "She opened the window and listened to the distant thunder.",
    "We could take the early train and be home before dinner.",
    "The children laughed at the puppet with the enormous hat.",
]
LANGUAGES = {
    "de": ["Der alte Mann ging langsam über die Brücke.",
           "Morgen fahren wir mit dem Zug nach Hamburg.",
           "Das Wetter war gestern kalt und sehr windig.",
           "Kannst du mir bitte das rote Buch geben?"],
    "fr": ["Le petit garçon regarde les bateaux sur la rivière.",
           "Nous allons au marché tous les samedis matin.",
           "Il fait beau aujourd'hui, mais demain il va pleuvoir.",
           "Pouvez-vous fermer la porte de la cuisine, s'il vous plaît?"],
    "es": ["El perro corre por el parque todas las mañanas.",
           "Mañana vamos a visitar a mis abuelos en el campo.",
           "La comida estaba muy caliente y deliciosa.",
           "¿Puedes abrir la ventana de la habitación?"],
    "it": ["Il treno per Roma parte alle otto di mattina.",
           "La nonna prepara la pasta ogni domenica.",
           "Abbiamo camminato lungo la spiaggia fino al tramonto.",
           "Potresti chiudere la finestra della cucina?"],
    "pt": ["O menino brincava com o cachorro no jardim.",
           "Amanhã vamos comprar frutas no mercado.",
           "A casa da minha tia fica perto do rio.",
           "Você pode fechar a porta da sala, por favor?"],
    "pl": ["Mój brat mieszka w małym domu nad jeziorem.",
           "Jutro pojedziemy pociągiem do Krakowa.",
           "Wczoraj było zimno i padał deszcz.",
           "Czy możesz otworzyć okno w kuchni?"],
}
ESPEAK_ENGLISH_VOICES = [("en", 160), ("en-us+f3", 150), ("en-us", 220), ("en-gb-x-rp+m3", 190)]
FESTIVAL_VOICES = ["kal_diphone", "ked_diphone", "cmu_us_slt_arctic_hts"]
FUNCTION_WORDS = set("""a an the and or but if of to in on at by for with from as is are was were be been
am do does did have has had i you he she it we they me him her us them my your his its our their this
that these those not no so than then there here what who which when where how can could will would shall
should may might must up out""".split())

# Kirshenbaum-style espeak phoneme names: a vowel's name starts with one of these (consonants are
# lower-case consonant letters or capitals such as S Z T D N C J R).
ESPEAK_VOWEL_START = set("aeiouyAEIOUVYW@03&68")

PRAAT_SCRIPT = r"""
form f0
  sentence wav
  sentence intervals
  sentence out
endform
s = Read from file: wav$
p = To Pitch (ac): 0.01, 75, 15, "no", 0.03, 0.45, 0.01, 0.35, 0.14, 600
t = Read Table from tab-separated file: intervals$
n = Get number of rows
writeFile: out$, ""
for i to n
  selectObject: t
  a = Get value: i, "start"
  b = Get value: i, "end"
  selectObject: p
  f = Get mean: a, b, "Hertz"
  appendFileLine: out$, fixed$(f, 3)
endfor
"""


def run(cmd, **kw):
    if cmd[0] == "sox" and "-R" not in cmd:
        cmd = ["sox", "-R"] + cmd[1:]  # repeatable: sox's dither and noise otherwise differ per run
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, **kw)
    if r.returncode != 0:
        raise RuntimeError("%s failed: %s" % (" ".join(cmd), r.stderr.strip()))
    return r


def wav_info(path):
    with wave.open(path) as w:
        return w.getframerate(), w.getnframes(), w.getnchannels()


def rms_db(path):
    out = run(["sox", path, "-n", "stats"]).stderr
    for ln in out.splitlines():
        if ln.startswith("RMS lev dB"):
            return float(ln.split()[3])
    raise RuntimeError("no RMS from sox stats for " + path)


# ------------------------------------------------------------------ truth helpers

def scale_truth(gt, factor, offset=0.0):
    """Every time t -> t * factor + offset (phones, syllables, words, duration)."""
    g = copy.deepcopy(gt)
    keys = ("start", "end", "vowel_start", "vowel_end")
    for lst in ("phones", "syllables", "words"):
        for item in g.get(lst) or []:
            for k in keys:
                if item.get(k) is not None:
                    item[k] = round(item[k] * factor + offset, 6)
    g["duration"] = round(g.get("duration", 0.0) * factor, 6)
    return g


def finish_truth(gt, name, path, source, **extra):
    rate, frames, ch = wav_info(path)
    gt = copy.deepcopy(gt)
    gt.update(extra)
    gt["name"], gt["source"] = name, source
    gt["sample_rate"], gt["channels"], gt["bits"] = rate, ch, 16
    gt["duration"] = round(frames / float(rate), 6)
    gt["n_vowels"] = gt["syllable_count"] = len(gt["syllables"])
    gt.setdefault("origins", [gt.get("origin", name)])
    return gt


def prominence_ref(accented, stress, function_word):
    """corpus-dev's reference level: 3 accented, 2 stressed content word, 1 stressed function word or
    secondary stress, 0 unstressed."""
    if accented:
        return 3
    if stress == 1:
        return 1 if function_word else 2
    if stress == 2:
        return 1
    return 0


# ------------------------------------------------------------------ perturbations

def codec_delay(tmp, ext, opts, rate):
    """Samples a codec round trip (sox encode, sox decode) delays a click by, at `rate`."""
    n = rate * 2
    imp = os.path.join(tmp, "imp_%d.wav" % rate)
    with wave.open(imp, "wb") as w:
        w.setnchannels(1), w.setsampwidth(2), w.setframerate(rate)
        w.writeframes(struct.pack("<%dh" % n, *[20000 * (-1) ** (i // 8) if rate // 2 <= i < rate // 2 + 160 else 0
                                               for i in range(n)]))
    enc = os.path.join(tmp, "imp." + ext)
    dec = os.path.join(tmp, "imp_dec.wav")
    run(["sox", imp] + opts + [enc])
    run(["sox", enc, "-b", "16", dec])
    with wave.open(dec) as w:
        x = struct.unpack("<%dh" % w.getnframes(), w.readframes(w.getnframes()))
    m = max(abs(v) for v in x)
    return next(i for i, v in enumerate(x) if abs(v) > 0.3 * m) - rate // 2


VARIANTS = {
    # name: (sox effects or special, time factor)
    "tempo085": (["tempo", "-s", "0.85"], 1 / 0.85),
    "tempo115": (["tempo", "-s", "1.15"], 1 / 1.15),
    "pitch-3": (["pitch", "-300"], 1.0),
    "pitch+3": (["pitch", "300"], 1.0),
    "reverb": (["reverb", "40", "50", "60", "100", "0", "0"], 1.0),  # reverberance 40 %, room 60 %
    "tel8k": (["sinc", "300-3400", "rate", "-v", "8000"], 1.0),
    "mp3_16k": ("mp3", 1.0),
    "vorbis_q-1": ("vorbis", 1.0),
    "white15": (("whitenoise", 15), 1.0),
    "pink12": (("pinknoise", 12), 1.0),
    "brown10": (("brownnoise", 10), 1.0),
    "pink20": (("pinknoise", 20), 1.0),
}
HUMAN_VARIANTS = list(VARIANTS)
SYNTH_VARIANTS = ["tel8k", "mp3_16k", "vorbis_q-1", "pink12", "tempo115", "reverb", "white15", "pitch-3"]


def perturb(src, dst, variant, tmp, delays):
    eff, _ = VARIANTS[variant]
    rate = wav_info(src)[0]
    if isinstance(eff, list):
        run(["sox", "-R", src, "-b", "16", dst] + eff)
    elif eff in ("mp3", "vorbis"):
        ext, opts = ("mp3", ["-C", "16"]) if eff == "mp3" else ("ogg", ["-C", "-1"])
        key = (ext, rate)
        if key not in delays:
            delays[key] = codec_delay(tmp, ext, opts, rate)
        enc = os.path.join(tmp, os.path.basename(dst) + "." + ext)
        run(["sox", src] + opts + [enc])
        n = wav_info(src)[1]
        d = delays[key]
        run(["sox", enc, "-b", "16", dst, "trim", "%ds" % max(0, d), "%ds" % n])
    else:
        kind, snr = eff
        dur = wav_info(src)[1] / float(rate)
        noise = os.path.join(tmp, os.path.basename(dst) + ".noise.wav")
        run(["sox", "-R", "-n", "-r", str(rate), "-c", "1", "-b", "16", noise, "synth", "%.6f" % dur, kind, "vol", "0.5"])
        gain_db = rms_db(src) - snr - rms_db(noise)
        run(["sox", "-R", "-m", "-v", "1", src, "-v", "%.6f" % (10 ** (gain_db / 20)), noise, "-b", "16", dst])
        os.remove(noise)


# ------------------------------------------------------------------ espeak-ng

class _EventId(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("unique_identifier", ctypes.c_uint), ("text_position", ctypes.c_int),
                ("length", ctypes.c_int), ("audio_position", ctypes.c_int), ("sample", ctypes.c_int),
                ("user_data", ctypes.c_void_p), ("id", _EventId)]


class Espeak:
    WORD, PHONEME = 1, 7

    def __init__(self):
        self.lib = ctypes.CDLL("libespeak-ng.so.1")
        self.rate = self.lib.espeak_Initialize(2, 0, None, 1)  # synchronous, phoneme events
        if self.rate <= 0:
            raise RuntimeError("espeak_Initialize failed")
        cbt = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event))
        self._cb = cbt(self._callback)
        self.lib.espeak_SetSynthCallback(self._cb)
        self.lib.espeak_TextToPhonemes.restype = ctypes.c_char_p

    def _callback(self, wav, n, ev):
        if wav and n > 0:
            self.samples.extend(wav[:n])
        i = 0
        while ev[i].type != 0:
            e = ev[i]
            if e.type == self.PHONEME:
                self.events.append(("ph", e.sample, e.id.string.decode("utf-8", "replace")))
            elif e.type == self.WORD:
                self.events.append(("word", e.sample, (e.text_position, e.length)))
            i += 1
        return 0

    def phoneme_string(self, text):
        p = ctypes.c_char_p(text.encode("utf-8"))
        parts = []
        while p.value:
            r = self.lib.espeak_TextToPhonemes(ctypes.pointer(p), 1, 0)  # UTF-8 text, ASCII phonemes
            if r is None:
                break
            parts.append(r.decode("utf-8", "replace"))
        return " ".join(parts)

    def synth(self, voice, rate_wpm, text):
        if self.lib.espeak_SetVoiceByName(voice.encode()) != 0:
            raise RuntimeError("espeak-ng has no voice " + voice)
        self.lib.espeak_SetParameter(1, rate_wpm, 0)
        self.samples, self.events = [], []
        b = text.encode("utf-8")
        self.lib.espeak_Synth(b, len(b) + 1, 0, 1, 0, 0x1, None, None)  # espeakCHARS_UTF8
        self.lib.espeak_Synchronize()
        return list(self.samples), list(self.events), self.phoneme_string(text)


def espeak_stresses(phonemes, names):
    """Stress (0/1/2) of each vowel in `names` (event phoneme names, in order), read from espeak's ASCII
    phoneme string by consuming the names one after another; None when they do not line up."""
    s = phonemes
    i, stress, out = 0, 0, []
    for nm in names:
        while i < len(s) and not s.startswith(nm, i):
            if s[i] == "'":
                stress = 1
            elif s[i] == ",":
                stress = stress or 2
            elif s[i] == " ":
                pass
            elif s[i] not in "_:-#=":
                return None
            i += 1
        if i >= len(s):
            return None
        i += len(nm)
        if nm[0] in ESPEAK_VOWEL_START:
            out.append(stress)
            stress = 0
    return out


def espeak_item(es, voice, wpm, text, name, wav_path, tmp):
    samples, events, phonemes = es.synth(voice, wpm, text)
    raw = os.path.join(tmp, name + ".raw.wav")
    with wave.open(raw, "wb") as w:
        w.setnchannels(1), w.setsampwidth(2), w.setframerate(es.rate)
        w.writeframes(struct.pack("<%dh" % len(samples), *samples))
    run(["sox", raw, "-b", "16", wav_path, "rate", "-v", "16000"])
    os.remove(raw)
    r = float(es.rate)
    ph = [(t / r, nm) for kind, t, nm in events if kind == "ph"]
    words_at = [(t / r, tl) for kind, t, tl in events if kind == "word"]
    phones = []
    for k, (t, nm) in enumerate(ph):
        end = ph[k + 1][0] if k + 1 < len(ph) else len(samples) / r
        if nm.startswith("_") or end <= t:
            continue
        phones.append({"phone": nm, "start": round(t, 6), "end": round(end, 6), "is_vowel": nm[0] in ESPEAK_VOWEL_START})
    vowels = [p for p in phones if p["is_vowel"]]
    stresses = espeak_stresses(phonemes, [p["phone"] for p in phones])
    if stresses is not None and len(stresses) != len(vowels):
        stresses = None
    tb = text.encode("utf-8")
    words = []
    for k, (t, (pos, ln)) in enumerate(words_at):
        word = tb[max(0, pos - 1):max(0, pos - 1) + ln].decode("utf-8", "replace")
        end = words_at[k + 1][0] if k + 1 < len(words_at) else len(samples) / r
        words.append({"word": word, "start": round(t, 6), "end": round(end, 6)})
    sylls = []
    for k, v in enumerate(vowels):
        wi = max([i for i, w in enumerate(words) if w["start"] <= v["start"] + 1e-9] or [0])
        word = words[wi]["word"] if words else ""
        st = stresses[k] if stresses is not None else None
        fw = word.lower().strip(".,?!¿¡'") in FUNCTION_WORDS if voice.startswith("en") else None
        sylls.append({"vowel": v["phone"], "vowel_start": v["start"], "vowel_end": v["end"],
                      "start": v["start"], "end": v["end"], "stress": st, "accented": None,
                      "function_word": fw, "word": word, "word_index": wi,
                      "prominence_ref": prominence_ref(False, st, fw) if st is not None and voice.startswith("en") else None})
    return {"text": text, "voice": voice, "rate_wpm": wpm, "timing": "synthesizer_phoneme_events",
            "timing_note": "libespeak-ng phoneme event sample positions (phone starts); phone end = next phone start",
            "espeak_phonemes": phonemes, "phones": phones, "syllables": sylls, "words": words,
            "has_accent": False, "has_stress": stresses is not None and voice.startswith("en"),
            "language": voice.split("-")[0].split("+")[0]}


# ------------------------------------------------------------------ Festival

FESTIVAL_SCHEME = r"""
(%s)
(set! utt (Utterance Text "%s"))
(utt.synth utt)
(utt.save.wave utt "%s" 'riff)
(set! fd (fopen "%s" "w"))
(mapcar (lambda (seg)
  (format fd "%%s\t%%s\t%%s\t%%s\t%%s\t%%s\t%%s\t%%s\n"
    (item.name seg) (item.feat seg "segment_start") (item.feat seg "end") (item.feat seg "ph_vc")
    (item.feat seg "R:SylStructure.parent.stress") (item.feat seg "R:SylStructure.parent.accented")
    (item.feat seg "R:SylStructure.parent.R:Intonation.daughter1.name")
    (item.feat seg "R:SylStructure.parent.parent.name")))
  (utt.relation.items utt 'Segment))
(fclose fd)
"""


def festival_item(voice, text, name, wav_path, tmp):
    raw = os.path.join(tmp, name + ".raw.wav")
    segs = os.path.join(tmp, name + ".segs")
    scm = os.path.join(tmp, name + ".scm")
    with open(scm, "w") as f:
        f.write(FESTIVAL_SCHEME % ("voice_" + voice, text.replace('"', ""), raw, segs))
    run(["festival", "--batch", scm])
    run(["sox", raw, "-b", "16", wav_path, "rate", "-v", "16000"])
    phones, sylls = [], []
    with open(segs) as f:
        rows = [ln.rstrip("\n").split("\t") for ln in f if ln.strip()]
    for nm, start, end, vc, stress, accented, tobi, word in rows:
        start, end = float(start), float(end)
        phones.append({"phone": nm, "start": round(start, 6), "end": round(end, 6), "is_vowel": vc == "+"})
        if vc != "+":
            continue
        acc = accented not in ("0", "")
        st = 1 if stress not in ("0", "") else 0
        fw = word.lower() in FUNCTION_WORDS
        sylls.append({"vowel": nm, "vowel_start": round(start, 6), "vowel_end": round(end, 6),
                      "start": round(start, 6), "end": round(end, 6), "stress": st, "accented": acc,
                      "tobi_accent": tobi if "*" in tobi else None, "function_word": fw,
                      "word": word, "prominence_ref": prominence_ref(acc, st, fw)})
    for p in (raw, segs, scm):
        os.remove(p)
    return {"text": text, "voice": voice, "timing": "synthesizer_segments",
            "timing_note": "Festival Segment relation times after synthesis", "phones": phones,
            "syllables": sylls, "words": [], "has_accent": True, "has_stress": True, "language": "en"}


# ------------------------------------------------------------------ Praat reference

def praat_reference(wav_path, gt, tmp):
    iv = os.path.join(tmp, gt["name"] + ".iv.tsv")
    out = os.path.join(tmp, gt["name"] + ".f0.txt")
    script = os.path.join(tmp, "f0.praat")
    if not os.path.exists(script):
        with open(script, "w") as f:
            f.write(PRAAT_SCRIPT)
    with open(iv, "w") as f:
        f.write("start\tend\n")
        for s in gt["syllables"]:
            f.write("%.6f\t%.6f\n" % (s["vowel_start"], s["vowel_end"]))
    run(["praat", "--run", script, os.path.abspath(wav_path), iv, out])
    vals = []
    with open(out) as f:
        for ln in f:
            ln = ln.strip()
            vals.append(None if not ln or "undefined" in ln else float(ln))
    os.remove(iv), os.remove(out)
    return {"wav": wav_path, "settings": {"pitch": "To Pitch (ac): 0.01, 75, 15, no, 0.03, 0.45, 0.01, 0.35, 0.14, 600"},
            "vowels": [{"start": s["vowel_start"], "end": s["vowel_end"], "f0_mean_hz": v}
                       for s, v in zip(gt["syllables"], vals)]}


# ------------------------------------------------------------------ main

def load_dev(corpus):
    items = {}
    for fn in sorted(os.listdir(corpus)):
        if fn.endswith(".json") and not fn.endswith(".praat.json"):
            name = fn[:-5]
            if "__" in name or not os.path.exists(os.path.join(corpus, name + ".wav")):
                continue
            with open(os.path.join(corpus, fn)) as f:
                items[name] = json.load(f)
    return items


def concat(parts, pauses, dst, tmp):
    """Concatenates 16 kHz mono files with silences between; returns each part's start time."""
    args, starts, t = [], [], 0.0
    for k, p in enumerate(parts):
        starts.append(t)
        rate, frames, _ = wav_info(p)
        t += frames / float(rate)
        args.append(p)
        if k < len(pauses):
            sil = os.path.join(tmp, "sil_%d.wav" % int(pauses[k] * 1000))
            if not os.path.exists(sil):
                run(["sox", "-n", "-r", str(rate), "-c", "1", "-b", "16", sil, "trim", "0", "%.3f" % pauses[k]])
            args.append(sil)
            t += int(round(pauses[k] * rate)) / float(rate)
    run(["sox"] + args + [dst])
    return starts


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    ap.add_argument("out", nargs="?", default=os.path.join(cache, "promanim", "dev-data"))
    ap.add_argument("--corpus", default=DEFAULT_CORPUS)
    ap.add_argument("--no-praat", action="store_true", help="skip the Praat F0 reference (no F0 scores)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--parts", default="perturb,espeak,festival,mono",
                    help="which kinds to (re)make, comma-separated (default all); the manifest lists the whole folder")
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    if os.path.realpath(out).startswith(os.path.realpath(os.path.join(HERE, "..")) + os.sep):
        sys.exit("make_dev_data.py: %s is inside the repository; give a folder outside it" % out)
    for tool in ("sox",) + (() if a.no_praat else ("praat",)):
        if not shutil.which(tool):
            sys.exit("make_dev_data.py: %s is not installed (scripts/setup.sh installs it)" % tool)
    dev = load_dev(a.corpus)
    if not dev:
        sys.exit("make_dev_data.py: no corpus in %s" % a.corpus)
    os.makedirs(out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="promanim-devdata-")
    made = []  # (name, truth)
    delays = {}
    parts = set(a.parts.split(","))
    try:
        # 1. perturbed copies
        jobs = []
        synth_k = 0
        for name, gt in sorted(dev.items()):
            if gt["source"] == "human":
                variants = HUMAN_VARIANTS
            else:
                variants = [SYNTH_VARIANTS[(synth_k + i) % len(SYNTH_VARIANTS)] for i in range(2)]
                synth_k += 2
            for v in variants:
                if "perturb" in parts:
                    jobs.append((name, gt, v))
        # codec delays first (shared by the jobs)
        for ext, opts in (("mp3", ["-C", "16"]), ("ogg", ["-C", "-1"])) if jobs else ():
            delays[(ext, 16000)] = codec_delay(tmp, ext, opts, 16000)

        def do_perturb(job):
            name, gt, v = job
            nm = "%s__%s" % (name, v)
            dst = os.path.join(out, nm + ".wav")
            perturb(os.path.join(a.corpus, name + ".wav"), dst, v, tmp, delays)
            g = scale_truth(gt, VARIANTS[v][1])
            return nm, finish_truth(g, nm, dst, "degraded", origin=name, origin_source=gt["source"], perturbation=v)

        with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
            made += list(ex.map(do_perturb, jobs))

        # 2. espeak-ng: English voices and rates, six other languages
        es = Espeak() if "espeak" in parts else None
        for vi, (voice, wpm) in enumerate(ESPEAK_ENGLISH_VOICES):
            for ti in range(vi, len(ENGLISH), 2) if es else ():  # each voice reads half the texts
                nm = "espx_%s_%d_s%02d" % (voice.replace("+", "_"), wpm, ti + 1)
                dst = os.path.join(out, nm + ".wav")
                g = espeak_item(es, voice, wpm, ENGLISH[ti], nm, dst, tmp)
                made.append((nm, finish_truth(g, nm, dst, "espeak", origin="text_en_%02d" % (ti + 1))))
        for lang, texts in sorted(LANGUAGES.items()) if es else ():
            for ti, text in enumerate(texts):
                nm = "lang_%s_s%02d" % (lang, ti + 1)
                dst = os.path.join(out, nm + ".wav")
                g = espeak_item(es, lang, 165, text, nm, dst, tmp)
                made.append((nm, finish_truth(g, nm, dst, "espeak", origin=nm)))

        # 3. Festival (when installed)
        if "festival" not in parts:
            pass
        elif shutil.which("festival"):
            for vi, voice in enumerate(FESTIVAL_VOICES):
                for ti in range(vi % 2, len(ENGLISH), 2):
                    nm = "fest_%s_s%02d" % (voice.split("_")[0] if "diphone" in voice else "slt", ti + 1)
                    dst = os.path.join(out, nm + ".wav")
                    try:
                        g = festival_item(voice, ENGLISH[ti], nm, dst, tmp)
                    except RuntimeError as e:
                        print("festival voice %s: %s (skipped)" % (voice, e), file=sys.stderr)
                        break
                    made.append((nm, finish_truth(g, nm, dst, "festival", origin="text_en_%02d" % (ti + 1))))
        else:
            print("festival not installed: no new Festival speech (scripts/setup.sh --dev-data, or apt-get install "
                  "festival festvox-kallpc16k festvox-kdlpc16k festvox-us-slt-hts)", file=sys.stderr)

        # 4. monologues: utterances of one source with pauses, truth offset
        groups = {"human": ["hum_cards_005", "hum_goforward", "hum_cards_002", "hum_cards_003"],
                  "festival": ["slt_s04", "slt_s06", "slt_s08"],
                  "espeak": ["esp_us_s03", "esp_us_s05", "esp_us_s07", "esp_us_s09", "esp_us_s01"]}
        for src, members in sorted(groups.items()) if "mono" in parts else ():
            members = [p for p in members if p in dev]
            if len(members) < 2:
                continue
            nm = "mono_%s" % src
            dst = os.path.join(out, nm + ".wav")
            pauses = [0.4 + 0.1 * (k % 6) for k in range(len(members) - 1)]
            starts = concat([os.path.join(a.corpus, p + ".wav") for p in members], pauses, dst, tmp)
            g = {"phones": [], "syllables": [], "words": [], "text": " ".join(dev[p]["text"] for p in members)}
            for p, t0 in zip(members, starts):
                s = scale_truth(dev[p], 1.0, t0)
                for k in ("phones", "syllables", "words"):
                    g[k] += s.get(k) or []
            base = dev[members[0]]
            for k in ("timing", "has_accent", "has_stress", "voice"):
                if k in base:
                    g[k] = base[k]
            made.append((nm, finish_truth(g, nm, dst, src, origin=members[0], origins=members)))

        # 5. Praat reference and files
        def write(item):
            nm, g = item
            with open(os.path.join(out, nm + ".json"), "w") as f:
                json.dump(g, f, indent=1, sort_keys=True)
            if not a.no_praat:
                with open(os.path.join(out, nm + ".praat.json"), "w") as f:
                    json.dump(praat_reference(os.path.join(out, nm + ".wav"), g, tmp), f, indent=1)
            return nm

        with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
            list(ex.map(write, made))
        every = []
        for fn in sorted(os.listdir(out)):
            if fn.endswith(".json") and not fn.endswith(".praat.json"):
                with open(os.path.join(out, fn)) as f:
                    every.append((fn[:-5], json.load(f)))
        with open(os.path.join(out, "manifest.tsv"), "w") as f:
            f.write("name\tsource\torigin_source\torigin\tperturbation\tvoice_or_origin\tlanguage\tn_vowels\tduration_s\n")
            for nm, g in every:
                f.write("\t".join(str(x) for x in (nm, g["source"], g.get("origin_source", g["source"]),
                                                  ",".join(g["origins"]), g.get("perturbation", ""),
                                                  g.get("voice", ""), g.get("language", "en"), g["n_vowels"],
                                                  g["duration"])) + "\n")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("%d files in %s (codec delays removed: %s samples)" % (len(made), out, delays))


if __name__ == "__main__":
    main()
