#include "promanim/schedule.hpp"

#include <algorithm>
#include <map>
#include "common/problems.hpp"

namespace promanim {

namespace {

// Consonant shapes join the vowel shapes where the rig can show them. A vowel's shape ends where a lip
// closure begins and starts again at its release, so open lips never fight shut ones.
void merge_consonants(std::vector<MouthEvent>& mouth, const std::vector<MouthEvent>& consonants,
                      const SchedulerParams::Shows& shows) {
    // A lip closure cuts the vowel shapes it falls in: one at or after a vowel's peak ends the vowel
    // there, one whose release comes before the peak starts it there. The closures are applied to each
    // vowel in their list order; only those within reach can change it, found by binary search (an hour
    // of speech has thousands of each, and every pair was 0.12 s of the schedule).
    std::vector<const MouthEvent*> closures;
    for (const MouthEvent& e : consonants)
        if (e.shape == "PP") closures.push_back(&e);
    std::vector<std::size_t> by_peak(closures.size()), by_release(closures.size());
    for (std::size_t i = 0; i < closures.size(); ++i) by_peak[i] = by_release[i] = i;
    std::stable_sort(by_peak.begin(), by_peak.end(), [&](std::size_t a, std::size_t b) { return closures[a]->peak_s < closures[b]->peak_s; });
    std::stable_sort(by_release.begin(), by_release.end(), [&](std::size_t a, std::size_t b) { return closures[a]->release_s < closures[b]->release_s; });
    std::vector<std::size_t> reach;
    std::vector<MouthEvent> vowels;
    for (MouthEvent v : mouth) {
        // Each cut keeps the end within max(end, peak + 10 ms) and the start within min(start,
        // peak - 10 ms), so no closure outside these bounds can meet either condition, whatever the order.
        const double end_bound = std::max(v.end_s, v.peak_s + 0.01), start_bound = std::min(v.start_s, v.peak_s - 0.01);
        reach.clear();
        auto p = std::lower_bound(by_peak.begin(), by_peak.end(), v.peak_s, [&](std::size_t i, double t) { return closures[i]->peak_s < t; });
        for (; p != by_peak.end() && closures[*p]->peak_s < end_bound; ++p) reach.push_back(*p);
        auto r = std::upper_bound(by_release.begin(), by_release.end(), start_bound, [&](double t, std::size_t i) { return t < closures[i]->release_s; });
        for (; r != by_release.end() && closures[*r]->release_s <= v.peak_s; ++r) reach.push_back(*r);
        std::sort(reach.begin(), reach.end());
        reach.erase(std::unique(reach.begin(), reach.end()), reach.end());
        for (const std::size_t i : reach) {
            const MouthEvent* k = closures[i];
            if (k->peak_s >= v.peak_s && k->peak_s < v.end_s) v.end_s = std::max(k->peak_s, v.peak_s + 0.01);
            if (k->release_s <= v.peak_s && k->release_s > v.start_s) v.start_s = std::min(k->release_s, v.peak_s - 0.01);
        }
        if (v.start_s < v.peak_s && v.peak_s < v.end_s) vowels.push_back(v);
    }
    for (const MouthEvent& e : consonants) {
        const bool shown = e.shape == "PP" ? shows.viseme_PP : e.shape == "FF" ? shows.viseme_FF
                         : e.shape == "SS" ? shows.viseme_SS : e.shape == "U" ? shows.viseme_U
                         : e.shape == "O" ? shows.viseme_O : shows.viseme_nn;
        if (shown) vowels.push_back(e);
    }
    std::stable_sort(vowels.begin(), vowels.end(), [](const MouthEvent& x, const MouthEvent& y) { return x.start_s < y.start_s; });
    mouth = std::move(vowels);
}

// Each vowel shape takes the shape of the first phone viseme (in list order) whose span holds its peak.
// The phones' visemes come in time order, so that is the first one, among those starting at or before
// the peak, whose end is past it: where the running maximum of their ends first passes the peak, found
// by binary search (every pair was quadratic in the length of the recording). Out of order, every
// viseme is tried.
void relabel_vowels(std::vector<MouthEvent>& mouth, const std::vector<MouthEvent>& visemes) {
    const bool in_order = std::is_sorted(visemes.begin(), visemes.end(),
                                         [](const MouthEvent& x, const MouthEvent& y) { return x.start_s < y.start_s; });
    std::vector<double> ends_so_far(visemes.size());
    for (std::size_t i = 0; i < visemes.size(); ++i)
        ends_so_far[i] = i == 0 ? visemes[i].end_s : std::max(ends_so_far[i - 1], visemes[i].end_s);
    for (MouthEvent& m : mouth) {
        if (!in_order) {
            for (const MouthEvent& v : visemes)
                if (v.start_s <= m.peak_s && m.peak_s < v.end_s) {
                    m.shape = v.shape;
                    break;
                }
            continue;
        }
        const auto started = static_cast<std::size_t>(
            std::upper_bound(visemes.begin(), visemes.end(), m.peak_s, [](double t, const MouthEvent& v) { return t < v.start_s; }) -
            visemes.begin());
        const auto first = static_cast<std::size_t>(std::upper_bound(ends_so_far.begin(), ends_so_far.end(), m.peak_s) - ends_so_far.begin());
        if (first < started) m.shape = visemes[first].shape;
    }
}

}  // namespace

SchedulerParams scheduler_params(const Profile& profile) {
    SchedulerParams p;
    p.lipsync = profile.lipsync;
    p.blinks = profile.blinks;
    p.gestures = profile.gestures;
    p.brows = profile.brows;
    p.mouth = profile.mouth;
    p.gaze = profile.gaze;
    p.base = profile.base;
    const Controllers& c = profile.controllers;
    SchedulerParams::Shows& s = p.shows;
    s.jaw = driven(c.jaw);
    s.blinks = driven(c.blink_left) || driven(c.blink_right);
    s.brow_raise = driven(c.brow_raise);
    s.brow_frown = driven(c.brow_frown);
    s.mouth_shape = driven(c.mouth_shape);
    s.vowel_visemes = driven(c.viseme_aa) && driven(c.viseme_E) && driven(c.viseme_I) && driven(c.viseme_O) &&
                      driven(c.viseme_U);
    s.viseme_PP = driven(c.viseme_PP);
    s.viseme_FF = driven(c.viseme_FF);
    s.viseme_SS = driven(c.viseme_SS);
    s.viseme_nn = driven(c.viseme_nn);
    s.viseme_U = driven(c.viseme_U);
    s.viseme_O = driven(c.viseme_O);
    s.look_morphs = driven(c.look_up) || driven(c.look_down) || driven(c.look_left) || driven(c.look_right);
    return p;
}

Schedule schedule_behaviour(const SpeechAnalysis& analysis, const Rig& rig, const SchedulerParams& params,
                            std::uint64_t seed) {
    const SchedulerParams::Shows& shows = params.shows;
    Schedule schedule;
    schedule.duration_s = analysis.duration_s;
    LipSync lips;
    if (params.lipsync.enabled && shows.jaw) {
        lips = schedule_lipsync(analysis, params.lipsync);
        schedule.jaw_open = std::move(lips.jaw_open);
    }
    if (params.blinks.enabled && shows.blinks) schedule.blinks = schedule_blinks(analysis.duration_s, params.blinks, seed);
    schedule.clips = schedule_gestures(analysis, rig, params.gestures, seed);
    if (shows.brow_raise || (params.brows.frowns && shows.brow_frown)) schedule.brows = schedule_brows(analysis, params.brows);
    if (shows.mouth_shape || shows.vowel_visemes)
        schedule.mouth = schedule_mouth(analysis, params.mouth, shows.vowel_visemes);
    // With phones the vowel's identity is known: its viseme replaces the one its formants suggested.
    if (shows.vowel_visemes && params.mouth.visemes) relabel_vowels(schedule.mouth, lips.vowel_visemes);
    merge_consonants(schedule.mouth, lips.consonants, shows);
    if (!params.gaze.eyes.empty() || shows.look_morphs) schedule.gaze = schedule_gaze(analysis, rig, params.gaze, seed);
    schedule.breaths = schedule_breaths(analysis, params.base);
    return schedule;
}

std::vector<std::string> validate(const Schedule& schedule) {
    Problems problems;
    auto report = [&problems](auto&&... parts) { problems.add(parts...); };
    const double end = schedule.duration_s + 1e-6;
    for (std::size_t i = 0; i < schedule.jaw_open.values.size(); ++i) {
        const float v = schedule.jaw_open.values[i];
        if (!(v >= 0.0f && v <= 1.0f)) report("jaw_open[", i, "] = ", v, " is outside [0, 1]");
    }
    double previous_end = 0.0;
    for (std::size_t i = 0; i < schedule.blinks.size(); ++i) {
        const BlinkEvent& b = schedule.blinks[i];
        const double blink_end = b.start_s + b.close_s + b.open_s;
        if (b.start_s < previous_end) report("blink ", i, " starts at ", b.start_s, " s before the previous one ends");
        if (blink_end > end) report("blink ", i, " ends at ", blink_end, " s, after the audio");
        if (b.close_s <= 0.0 || b.open_s <= 0.0) report("blink ", i, " has a non-positive phase");
        previous_end = blink_end;
    }
    std::map<CharacterSet, double> set_end;
    for (std::size_t i = 0; i < schedule.clips.size(); ++i) {
        const ClipEvent& c = schedule.clips[i];
        if (!(c.start_s >= -1e-9 && c.end_s <= end && c.start_s < c.end_s))
            report("clip ", i, " (", c.clip, ") spans ", c.start_s, "-", c.end_s, " s, outside the audio");
        if (!(c.stroke_s >= c.start_s - 1e-9 && c.stroke_s <= c.end_s + 1e-9))
            report("clip ", i, " (", c.clip, ") has its stroke outside the clip");
        if (c.speed <= 0.0) report("clip ", i, " has speed ", c.speed);
        auto [it, inserted] = set_end.try_emplace(c.set, -1.0);
        if (c.start_s < it->second - 1e-9) report("clip ", i, " (", c.clip, ") overlaps the previous ", to_string(c.set), " clip");
        it->second = c.end_s;
    }
    for (std::size_t i = 0; i < schedule.brows.size(); ++i) {
        const BrowEvent& b = schedule.brows[i];
        if (!(b.start_s < b.peak_s && b.peak_s < b.end_s && b.end_s <= end)) report("brow event ", i, " is malformed");
        if (!(b.amount >= 0.0 && b.amount <= 1.0)) report("brow event ", i, " amount outside [0, 1]");
    }
    for (std::size_t i = 0; i < schedule.mouth.size(); ++i) {
        const MouthEvent& m = schedule.mouth[i];
        if (!(m.start_s < m.peak_s && m.peak_s < m.end_s && m.end_s <= end && m.release_s < m.end_s))
            report("mouth event ", i, " is malformed");
    }
    double breathed_to = 0.0;
    for (std::size_t i = 0; i < schedule.breaths.size(); ++i) {
        const BreathEvent& b = schedule.breaths[i];
        if (!(b.start_s < b.peak_s && b.peak_s < b.end_s && b.end_s <= end)) report("breath ", i, " is malformed");
        if (b.start_s < breathed_to - 1e-9) report("breath ", i, " starts before the previous one ends");
        breathed_to = b.end_s;
    }
    for (std::size_t i = 1; i < schedule.gaze.size(); ++i)
        if (schedule.gaze[i].start_s < schedule.gaze[i - 1].start_s) report("gaze shift ", i, " is out of order");
    return problems.take();
}

}  // namespace promanim
