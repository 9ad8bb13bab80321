#!/usr/bin/env python3
"""Speech in other languages with its phone truth, from libespeak-ng's own phoneme events.

usage: scripts/espeak_phone_truth.py OUT_DIR [--voices fr,de,es,it,ru,cmn-latn-pinyin] [--rate WPM]

Writes OUT_DIR/esp_VOICE_sNN.wav (16-bit mono at eSpeak's 22050 Hz) and OUT_DIR/esp_VOICE_sNN.json in
the dev corpus's truth format (phones with start, end, is_vowel; duration; text), so
../shared/corpus-dev/lipsync_score.py scores them like the corpus's own esp_us files.

How the truth is obtained (the `espeak-ng` command line cannot print timings, and `--pho` needs an
mbrola voice): the text is synthesised through libespeak-ng (ctypes, no build step) with phoneme
events on (espeak_Initialize's phoneme event option). Each espeakEVENT_PHONEME event carries the phoneme's first
sample, so a phone runs from its event to the next one. The text is synthesised twice, once with
eSpeak mnemonics (the names the scorer reads: p b m, `ph`, vowels by their first letter) and once
with IPA, which says unambiguously which phones are vowels (the first letter of the IPA form is a
vowel symbol); the two event lists pair one to one (checked: same count, pauses in the same places; the audio
and the times are the mnemonic run's, the IPA run's timing differs by a few ms).
Mnemonics are normalised where a language's table marks a secondary articulation that the scorer
would not recognise: Russian palatalised p; b; m; become p b m (the lips still close), length marks
(:) are dropped from them, a lone palatalisation event (`;`) joins the phone before it, Spanish's
approximant `B` [β] becomes `v` (lips near, not shut; the scorer would lower-case it to a /b/), and
pauses (_, _:, _!, _|) are `pau`.
"""
import ctypes
import json
import os
import struct
import sys
import wave

SENTENCES = {
    # Everyday sentences, a few per language, chosen for ordinary running speech (not for bilabials).
    'fr': ["Bonjour, je m'appelle Pierre et j'habite à Paris depuis trois ans.",
           "Le petit bateau blanc part demain matin vers le port de Marseille.",
           "Nous avons mangé une bonne soupe de poisson au bord de la mer.",
           "Mon frère préfère les pommes, mais ma mère aime beaucoup les prunes."],
    'de': ["Guten Morgen, wir möchten bitte zwei Tassen Kaffee und ein Stück Kuchen.",
           "Mein Bruder wohnt seit vielen Jahren in einem kleinen Dorf am Meer.",
           "Der Bus nach Berlin fährt um halb neun vom Bahnhof ab.",
           "Im Sommer gehen wir oft mit dem Hund im Park spazieren."],
    'es': ["Buenos días, me llamo Pablo y vivo en Madrid con mi familia.",
           "Mañana por la mañana vamos a la playa a bañarnos en el mar.",
           "El perro de mi vecino come pan y bebe mucha agua por la tarde.",
           "Compramos manzanas, plátanos y pimientos en el mercado del pueblo."],
    'it': ["Buongiorno, mi chiamo Paolo e abito a Roma da molti anni.",
           "Il bambino mangia una mela e beve un bicchiere di latte.",
           "Domani mattina prendiamo il treno per Milano alle nove.",
           "Mia madre prepara sempre una buona pasta con il pomodoro."],
    'ru': ["Привет, меня зовут Пётр, я живу в Москве.",
           "Мы пошли в парк, чтобы немного погулять с собакой.",
           "Мама купила молоко, масло и белый хлеб в магазине.",
           "Завтра будет тёплая погода, и мы поедем на море."],
    'cmn-latn-pinyin': ["ni3 hao3, wo3 jiao4 bai2 ming2, wo3 men2 qu4 pao3 bu4 ba5.",
                        "ma1 ma1 mai3 le5 hen3 duo1 ping2 guo3 he2 mian4 bao1.",
                        "ming2 tian1 wo3 men5 yi4 qi3 qu4 bei3 jing1 kan4 peng2 you5.",
                        "ba4 ba5 mei3 tian1 zao3 shang5 dou1 he1 yi4 bei1 cha2."],
}

AUDIO_OUTPUT_SYNCHRONOUS = 2
EVENT_LIST_TERMINATED, EVENT_PHONEME = 0, 7
POS_CHARACTER, CHARS_UTF8 = 1, 1
RATE = 1
IPA_VOWELS = set('aeiouyæɑɒɐɔəɘɛɜɞɤɨɪʉʊʌɯɵøœɶʏɚɝ')


class Event(ctypes.Structure):
    _fields_ = [('type', ctypes.c_int), ('unique_identifier', ctypes.c_uint), ('text_position', ctypes.c_int),
                ('length', ctypes.c_int), ('audio_position', ctypes.c_int), ('sample', ctypes.c_int),
                ('user_data', ctypes.c_void_p), ('id', ctypes.c_char * 8)]


CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(Event))


class Synth:
    def __init__(self):
        try:
            self.lib = ctypes.CDLL('libespeak-ng.so.1')
        except OSError as e:
            raise SystemExit('espeak_phone_truth.py: libespeak-ng.so.1 not found (Debian package libespeak-ng1): %s' % e)
        self.samples, self.events = [], []
        self.callback = CALLBACK(self._on_audio)  # kept alive as long as the library may call it
        self.rate = 0

    def _initialise(self, ipa):
        # libespeak-ng 1.51 reads the phoneme event options (1 = events, 2 = IPA names) only here.
        self.rate = self.lib.espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, None, 3 if ipa else 1)
        if self.rate <= 0:
            raise SystemExit('espeak_phone_truth.py: espeak_Initialize failed')
        self.lib.espeak_SetSynthCallback(self.callback)

    def _on_audio(self, wav, count, events):
        if wav and count > 0:
            self.samples.extend(wav[:count])
        i = 0
        while events[i].type != EVENT_LIST_TERMINATED:
            if events[i].type == EVENT_PHONEME:
                self.events.append((events[i].sample, events[i].id.decode('utf-8', 'replace').rstrip('\0')))
            i += 1
        return 0

    def run(self, voice, text, wpm, ipa):
        self._initialise(ipa)
        if self.lib.espeak_SetVoiceByName(voice.encode()) != 0:
            raise SystemExit('espeak_phone_truth.py: no eSpeak voice %r' % voice)
        self.lib.espeak_SetParameter(RATE, wpm, 0)
        self.samples, self.events = [], []
        data = text.encode('utf-8') + b'\0'
        if self.lib.espeak_Synth(data, len(data), 0, POS_CHARACTER, 0, CHARS_UTF8, None, None) != 0:
            raise SystemExit('espeak_phone_truth.py: espeak_Synth failed for %r' % text)
        self.lib.espeak_Synchronize()
        return list(self.samples), list(self.events)


def normalise(mnemonic):
    if mnemonic.startswith('_'):
        return 'pau'
    if mnemonic == 'B':
        # Spanish's bilabial approximant [β] (intervocalic b): the lips come near, they do not shut.
        # The scorer lower-cases names, so `B` would read as a /b/ whose lips must close; `v` is the
        # scorer's other labial, counted neither as a closure nor as chatter.
        return 'v'
    return mnemonic.replace(';', '').replace(':', '') if mnemonic[:1] in 'pbm' else mnemonic


def truth(synth, voice, text, wpm):
    samples, names = synth.run(voice, text, wpm, ipa=False)
    _, ipas = synth.run(voice, text, wpm, ipa=True)
    # The IPA run only names the phones: its timing differs by a few ms (pause lengths vary between
    # runs), but the phone sequence is the same, pauses (no IPA) in the same places.
    if len(names) != len(ipas) or any(a.startswith('_') and b for (_, a), (_, b) in zip(names, ipas)):
        raise SystemExit('espeak_phone_truth.py: the mnemonic and IPA runs differ for %r (%s)' % (text, voice))
    n = len(samples)
    # A modifier event that is not a phone (a lone `;`: palatalisation, IPA `ʲ` in Russian, none in
    # Spanish) is part of the phone before it.
    events = [(at, name, ipa) for (at, name), (_, ipa) in zip(names, ipas)
              if name and name != ';' and (ipa or name.startswith('_'))]
    phones = []
    for k, (at, name, ipa) in enumerate(events):
        end = events[k + 1][0] if k + 1 < len(events) else n
        if end <= at:
            continue
        sound = ipa.lstrip('ˈˌ')
        # A vowel, or a glide fused with its vowel (Russian `ja`).
        vowel = sound[:1] in IPA_VOWELS or (sound[:1] in 'jw' and sound[1:2] in IPA_VOWELS)
        phones.append({'phone': normalise(name), 'espeak': name, 'ipa': ipa, 'start': round(at / synth.rate, 6),
                       'end': round(min(end, n) / synth.rate, 6), 'is_vowel': vowel and not name.startswith('_')})
    return samples, phones


def main(argv):
    if not argv or argv[0] in ('-h', '--help'):
        print(__doc__.strip())
        return 2
    out = argv[0]
    voices = list(SENTENCES)
    wpm = 175
    if '--voices' in argv:
        voices = argv[argv.index('--voices') + 1].split(',')
    if '--rate' in argv:
        wpm = int(argv[argv.index('--rate') + 1])
    os.makedirs(out, exist_ok=True)
    synth = Synth()
    for voice in voices:
        if voice not in SENTENCES:
            raise SystemExit('espeak_phone_truth.py: no sentences for voice %r (have %s)' % (voice, ', '.join(SENTENCES)))
        for i, text in enumerate(SENTENCES[voice], 1):
            samples, phones = truth(synth, voice, text, wpm)
            name = 'esp_%s_s%02d' % (voice.split('-')[0], i)
            with wave.open(os.path.join(out, name + '.wav'), 'wb') as w:
                w.setnchannels(1)
                w.setsampwidth(2)
                w.setframerate(synth.rate)
                w.writeframes(struct.pack('<%dh' % len(samples), *samples))
            doc = {'name': name, 'source': 'espeak', 'voice': voice, 'rate_wpm': wpm, 'text': text,
                   'sample_rate': synth.rate, 'duration': round(len(samples) / synth.rate, 6),
                   'timing': 'synthesizer_phoneme_events', 'phones': phones}
            with open(os.path.join(out, name + '.json'), 'w', encoding='utf-8') as f:
                json.dump(doc, f, ensure_ascii=False, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
