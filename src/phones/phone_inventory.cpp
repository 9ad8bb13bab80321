// The phone set the lip sync speaks: CMUdict's 39 ARPAbet phones (what pocketsphinx's en-us model
// recognises) and eSpeak NG's English mnemonics mapped onto them for words CMUdict lacks.
#include <algorithm>
#include <array>
#include <cstring>
#include <map>
#include <sstream>

#include "promanim/phones.hpp"

namespace promanim {

namespace {

constexpr std::array<const char*, 15> kVowels = {"AA", "AE", "AH", "AO", "AW", "AY", "EH", "ER",
                                                 "EY", "IH", "IY", "OW", "OY", "UH", "UW"};
constexpr std::array<const char*, 24> kConsonants = {"B", "CH", "D", "DH", "F", "G", "HH", "JH", "K", "L", "M", "N",
                                                     "NG", "P", "R", "S", "SH", "T", "TH", "V", "W", "Y", "Z", "ZH"};

bool in(const std::string& phone, const char* const* first, const char* const* last) {
    return std::any_of(first, last, [&](const char* p) { return phone == p; });
}

// eSpeak NG en-us mnemonics (docs/phonemes in espeak-ng) to ARPAbet. Vowels with a following r in
// their name (r-coloured, A@ O@ e@ i@ U@) become the vowel and R, as CMUdict writes them.
const std::map<std::string, std::string>& espeak_table() {
    static const std::map<std::string, std::string> table = {
        {"a", "AE"}, {"aa", "AE"}, {"a#", "AH"}, {"A:", "AA"}, {"A", "AA"}, {"A@", "AA R"}, {"A~", "AA"}, {"aI", "AY"},
        {"aI@", "AY ER"}, {"aI3", "AY ER"}, {"aU", "AW"}, {"aU@", "AW ER"}, {"@", "AH"}, {"@2", "AH"}, {"@5", "AH"},
        {"@L", "AH L"}, {"@-", "AH"}, {"3:", "ER"}, {"3", "ER"}, {"E", "EH"}, {"E2", "EH"}, {"e@", "EH R"}, {"eI", "EY"},
        {"I", "IH"}, {"I2", "IH"}, {"I#", "IH"}, {"i", "IY"}, {"i:", "IY"}, {"i@", "IY R"}, {"i@3", "IY R"}, {"0", "AA"},
        {"O", "AO"}, {"O:", "AO"}, {"O@", "AO R"}, {"o@", "AO R"}, {"OI", "OY"}, {"oU", "OW"}, {"oU#", "OW"}, {"U", "UH"},
        {"u:", "UW"}, {"U@", "UH R"}, {"V", "AH"}, {"p", "P"}, {"b", "B"}, {"t", "T"}, {"t#", "T"}, {"t2", "T"},
        {"d", "D"}, {"d#", "D"}, {"k", "K"}, {"g", "G"}, {"f", "F"}, {"v", "V"}, {"T", "TH"}, {"D", "DH"}, {"s", "S"},
        {"z", "Z"}, {"S", "SH"}, {"Z", "ZH"}, {"h", "HH"}, {"x", "HH"}, {"m", "M"}, {"m-", "M"}, {"n", "N"},
        {"n-", "N"}, {"N", "NG"}, {"l", "L"}, {"l-", "L"}, {"r", "R"}, {"r-", "R"}, {"w", "W"}, {"j", "Y"},
        {"tS", "CH"}, {"dZ", "JH"}, {"W", "W"}};
    return table;
}

}  // namespace

bool is_vowel_phone(const std::string& phone) { return in(phone, kVowels.data(), kVowels.data() + kVowels.size()); }

bool is_bilabial_phone(const std::string& phone) { return phone == "P" || phone == "B" || phone == "M"; }

bool is_arpabet_phone(const std::string& phone) {
    return phone == "SIL" || is_vowel_phone(phone) || in(phone, kConsonants.data(), kConsonants.data() + kConsonants.size());
}

std::vector<std::string> espeak_to_arpabet(const std::string& espeak_phonemes) {
    std::vector<std::string> out;
    std::string token;
    auto flush = [&] {
        // Stress and length marks are not phones: ' primary, , secondary, % unstressed, = syllabic.
        token.erase(std::remove_if(token.begin(), token.end(), [](char c) { return std::strchr("',%=!", c) != nullptr; }),
                    token.end());
        if (token.empty()) return;
        const auto it = espeak_table().find(token);
        if (it != espeak_table().end()) {
            std::istringstream parts(it->second);
            for (std::string p; parts >> p;) out.push_back(p);
        }
        token.clear();
    };
    for (const char c : espeak_phonemes) {
        if (c == '_' || c == ' ' || c == '\n' || c == '\t') flush();
        else token += c;
    }
    flush();
    return out;
}

}  // namespace promanim
