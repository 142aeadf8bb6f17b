// Every installed eSpeak NG voice speaks a sample in its own phonemes, and the shipped
// IPA -> viseme mapping must know every phoneme it emits; every phoneme event pairs with
// the synthesizer's own start of that phoneme (PhonemeAligner).
// ctest-labels: speech
//
// The inventory test prints every voice's phoneme inventory with the visemes each symbol maps
// to, for reviewing the mapping (`test_voice_coverage "phoneme inventory*"`).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "common/speech_engine/synthesis/timeline_builder.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;

namespace {

// Read natively by every voice: the pangram with that voice's letter-to-sound rules, the
// numbers and the letter names in the voice's own words.
constexpr std::string_view kCommonSample =
    "The quick brown fox jumps over the lazy dog. "
    "0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 30 40 50 60 70 80 90 100 200 1000 2000 1234567. "
    "a b c d e f g h i j k l m n o p q r s t u v w x y z.";

// Native text for languages whose own spelling the common sample cannot reach: other
// scripts, and letters (ł, ř, ñ, ŋ...) outside English. Chinese characters only for
// Cantonese: eSpeak NG 1.51's cmn and hak read them as English ("Chinese letter").
struct NativeSample {
  std::string_view language;
  std::string_view text;
};

constexpr NativeSample kNativeSamples[] = {
    // Cyrillic
    {"ru", "Съешь же ещё этих мягких французских булок, да выпей чаю. Щука, ёж, цапля, рыба, мышь."},
    {"uk", "Чуєш їх, доцю, га? Кумедна ж ти, прощайся без ґольфів! Щастя, юшка, ярмарок."},
    {"be", "У Іўі худы жвавы чорт у зялёнай камізэльцы пабег пад'есці фаршу з юшкай."},
    {"bg", "Ах, чудна българска земьо, полюшвай цъфтящи жита. Щастие, юг, ям."},
    {"mk", "Ѕидарски пејзаж: шугав билмез со чудење џвака ќофте и кељ на туѓ цех."},
    {"sr", "Љубазни фењерџија чађавог лица хоће да ми покаже штос. "
           "Ljubazni fenjerdžija čađavog lica hoće da mi pokaže štos."},
    {"kk", "Қазақстан Орталық Азиядағы мемлекет. Әнші, өлең, ұл, үй, һауа, іні, ғалым, қыз, ңың."},
    {"ky", "Кыргызстан Борбордук Азиядагы мамлекет. Өңүр, үй, жүрөк, ыр."},
    {"ba", "Башҡортостан Республикаһы. Әсәй, өй, ҙур, ҫу, ғүмер, ҡыҙ, аң, үлән."},
    {"tt", "Татарстан Республикасы. Әни, өй, үзәк, җир, һава, таң, кыш."},
    {"cv", "Чăваш Республики. Ăслă, ĕç, ӳпке, çын, хăвăрт."},
    {"nog", "Ногай тили. Мен сени суьемен, оьзен, йырав."},
    // Greek
    {"el", "Ξεσκεπάζω την ψυχοφθόρα βδελυγμία. Γάτα, γεια, μπαμπάς, ντομάτα, γκολ, τσάι, τζάκι."},
    {"grc", "Γαζέες καὶ μυρτιὲς δὲν θὰ βρῶ πιὰ στὸ χρυσαφὶ ξέφωτο. Ἄνδρα μοι ἔννεπε, Μοῦσα, πολύτροπον."},
    // Devanagari, Bengali and the other Indic scripts
    {"hi", "नमस्ते, आप कैसे हैं? मैं ठीक हूँ। क्षत्रिय ऋषि ज्ञान, फ़ोटो, ख़ुश, पढ़ना, लड़का, घर, झंडा, ढोल, भालू।"},
    {"mr", "नमस्कार, तुम्ही कसे आहात? मराठी भाषा, बाळ, ज्ञान, झाड, चहा।"},
    {"ne", "नमस्ते, तपाईंलाई कस्तो छ? म नेपाली भाषा बोल्छु।"},
    {"kok", "तुमी कशें आसात? हांव कोंकणी भास उलयता।"},
    {"bn", "আমি বাংলায় গান গাই। তুমি কেমন আছ? ক্ষমা, ঋষি, বড়, আষাঢ়, যোগ, ঝড়।"},
    {"as", "মই অসমীয়া ভাষা কওঁ। ৰাজ্য, ৱাহ, ঘৰ।"},
    {"bpy", "মি বিষ্ণুপ্রিয়া মণিপুরী ঠার পাঙর।"},
    {"gu", "તમે કેમ છો? હું ગુજરાતી બોલું છું. ળ, ક્ષમા, જ્ઞાન, ઘર."},
    {"pa", "ਤੁਸੀਂ ਕਿਵੇਂ ਹੋ? ਮੈਂ ਪੰਜਾਬੀ ਬੋਲਦਾ ਹਾਂ। ਖ਼ਬਰ, ਗ਼ਜ਼ਲ, ਜ਼ਮੀਨ, ਫ਼ੌਜ, ਕੁੜੀ, ਘਰ।"},
    {"or", "ଆପଣ କେମିତି ଅଛନ୍ତି? ମୁଁ ଓଡ଼ିଆ କହେ। ଘର, ଝଡ଼।"},
    {"ta", "நீங்கள் எப்படி இருக்கிறீர்கள்? நான் தமிழ் பேசுகிறேன். தமிழ், வாழை, பள்ளி, கற்று, அன்பு."},
    {"te", "మీరు ఎలా ఉన్నారు? నేను తెలుగు మాట్లాడతాను. ఘనం, ఝరి, ళ."},
    {"kn", "ನೀವು ಹೇಗಿದ್ದೀರಿ? ನಾನು ಕನ್ನಡ ಮಾತನಾಡುತ್ತೇನೆ. ಘಟ, ಳ, ಋಷಿ."},
    {"ml", "നിങ്ങൾക്ക് സുഖമാണോ? ഞാൻ മലയാളം സംസാരിക്കുന്നു. മഴ, കറി, വാഴ, പള്ളി."},
    {"si", "ඔබට කොහොමද? මම සිංහල කතා කරනවා. අම්මා, ගෙදර, ඳ, ඬ."},
    // Arabic script and Hebrew
    {"ar", "صِفْ خَلْقَ خَوْدٍ كَمِثْلِ الشَّمْسِ إِذْ بَزَغَتْ يَحْظَى الضَّجِيعُ بِهَا نَجْلَاءَ مِعْطَارِ. "
           "قَالَ، عَيْن، غَيْم، حُبّ، ذَهَب، ثَوْب، طَيْر، ظِلّ."},
    {"fa", "سلام، حال شما چطور است؟ من فارسی صحبت می‌کنم. گل، چای، پدر، ژاله، قند، خوب، غذا."},
    {"ur", "آپ کیسے ہیں؟ میں اردو بولتا ہوں۔ ٹوپی، ڈاک، لڑکا، گھر، چائے، پانی، ژالہ، خط۔"},
    {"sd", "توهان ڪيئن آهيو؟ مان سنڌي ڳالهايان ٿو. ٻار، ڄاڻ، ڃ، ڱ."},
    {"ug", "ياخشىمۇسىز؟ مەن ئۇيغۇرچە سۆزلەيمەن. ئۆي، ئۈزۈم، خەت، غاز، ڭ."},
    {"he", "דג סקרן שט בים מאוכזב ולפתע מצא חברה. שלום, תודה, בוקר טוב."},
    // East and South-East Asia, Caucasus, Ethiopia, Cherokee
    {"ja", "いろはにほへと ちりぬるを わかよたれそ つねならむ うゐのおくやま けふこえて あさきゆめみし ゑひもせす。"
           "カタカナ、ファイル、ヴァイオリン、ティー、ジャム、きって、ほん、りょこう、しゅくだい、ちゃ。"},
    {"ko", "안녕하세요? 저는 한국어를 합니다. 다람쥐 헌 쳇바퀴에 타고파. 꽃, 빵, 짜다, 싸다, 떡, 의사, 왜."},
    {"ka", "გამარჯობა, როგორ ხარ? მე ქართულად ვლაპარაკობ. ღვინო, ყავა, წყალი, ჭიქა, ჯავახი, ჰაერი, ძმა, ცა."},
    {"hy", "Բարեւ, ինչպես ես: Ես հայերեն եմ խոսում: Ղազար, ճաշ, ձուկ, ծով, ռադիո, փող, քար, օր, ֆիլմ, ջուր:"},
    {"hyw", "Բարեւ, ինչպէս ես: Ես հայերէն կը խօսիմ: Ղազար, ճաշ, ձուկ, ծով, ռադիո, փող, քար, օր, ֆիլմ, ջուր:"},
    {"am", "ሰላም፣ እንዴት ነህ? እኔ አማርኛ እናገራለሁ። ጤና፣ ጨው፣ ቀን፣ ጸሐይ፣ ኳስ።"},
    {"th", "สวัสดีครับ คุณสบายดีไหม ผมพูดภาษาไทย น้ำ ข้าว เงิน"},
    {"my", "မင်္ဂလာပါ။ နေကောင်းလား။ မြန်မာစကား ပြောပါတယ်။"},
    {"shn", "မႂ်ႇသုင်ၶႃႈ ၽႃႇသႃႇတႆး"},
    {"chr", "ᎣᏏᏲ. ᏙᎯᏧ? ᏣᎳᎩ ᎦᏬᏂᎯᏍᏗ."},
    // English: the r-coloured and centring vowels, syllabic consonants and the glottal stop
    {"en", "She measured the pleasure of singing near the fair, pure, far, north shore. Choice, boy, foot, good, "
           "caught, hot, button, little, fire, hour, cure, bird, butter, judge, thing, wheat, yes, hat."},
    // Latin-script languages, for letters and spellings English lacks
    {"de", "Zwölf Boxkämpfer jagen Viktor quer über den großen Sylter Deich. Pfeffer, Zucker, ich, ach, Häuser, Bäume."},
    {"lb", "Moien, wéi geet et? Ech schwätzen Lëtzebuergesch. Äppel, Zuch, Kéis."},
    {"nl", "Pa's wijze lynx bezag vroom het fikse aquaduct. Ui, huis, schrijven, gooi, leeuw, goed."},
    {"af", "Jong Xhosa-vroue met wiskunde lig op, terwyl die boer kwaad is. Ui, eeu, gesê, môre, hoe."},
    {"fr", "Portez ce vieux whisky au juge blond qui fume. Un bon vin blanc brun, l'œuf, huit, oignon, pays."},
    {"ht", "Mwen pale kreyòl. Ou, yo, chat, jwenn, manje, pwen."},
    {"es", "El veloz murciélago hindú comía feliz cardillo y kiwi. La cigüeña tocaba el saxofón detrás del palenque de paja. "
           "Perro, llama, niño, agua."},
    {"an", "A luenga aragonesa, chiquet, xiada, muito, fillo."},
    {"ca", "Jove xef, porti whisky amb quinze glaçons d'hidrogen, coi! Lleida, paella, col·legi, guix."},
    {"pt", "Luís argüia à Júlia que brações, fé, chá, óxido, pôr e zângão eram palavras do português. Pão, mãe, põe, filho, ninho."},
    {"it", "Quel vituperabile xenofobo zelante assaggia il whisky ed esclama: alleluja! Gli gnocchi, pizza, sciarpa, figlio."},
    {"ro", "Muzicologă în bej vând whisky și tequila, preț fix. Țară, întâi, ochi, ghem."},
    {"pap", "Bon dia, kon ta bai? Mi ta papia Papiamentu. Chuchubi, yen."},
    {"la", "Gallia est omnis divisa in partes tres. Quae, caelum, philosophia, ius."},
    {"pl", "Pchnąć w tę łódź jeża lub ośm skrzyń fig. Zażółć gęślą jaźń. Rzeka, dziecko, chrząszcz."},
    {"cs", "Příliš žluťoučký kůň úpěl ďábelské ódy. Chléb, dědeček, hřích."},
    {"sk", "Kŕdeľ šťastných ďatľov učí pri ústí Váhu mĺkveho koňa obhrýzať kôru a žrať čerstvé mäso."},
    {"sl", "Šerif bo za vajo spet kuhal domače žgance. Čevelj, džem."},
    {"hr", "Gojazni đačić s biciklom drži hmelj i finu vatu u džepu nošnje."},
    {"bs", "Gojazni đačić s biciklom drži hmelj i finu vatu u džepu nošnje."},
    {"hu", "Árvíztűrő tükörfúrógép. Egy hűtlen vejét fülöncsípő, dühös mexikói úr Wesselényinél mázol Quitóban. Gyógy, ty, ly, dzs."},
    {"fi", "Törkylempijävongahdus. Hyvä, öljy, äänestää, kenkä, hattu."},
    {"et", "Põdur Zagrebi tšellomängija-följetonist Ciqo külmetas kehvas garaažis. Õun, šokolaad."},
    {"smj", "Buorre biejvve! Mån sáhkav julevsámegiellaj. Áhkko, ŋ."},
    {"lv", "Glāžšķūņa rūķīši dzērumā čiepj Baha koncertflīģeļu vākus. Ļoti, dž, ŗ."},
    {"ltg", "Latgalīšu volūda: ōbeļs, myužs, ļaudis, dzeive."},
    {"lt", "Įlinkdama fechtuotojo špaga sublykčiojusi pragręžė apvalų arbūzą. Dž, ch, ū."},
    {"sv", "Flygande bäckasiner söka hwila på mjuka tuvor. Sju sjösjuka sjömän, kjol, tjugo, hus, rött."},
    {"da", "Høj bly gom vandt fræk sexquiz på wc. Rødgrød med fløde, mad, hav."},
    {"nb", "Vår sære Zulu fra badeøya spilte jo whist og quickstep i min taxi. Kjøre, skje, rødt, hus."},
    {"is", "Kæmi ný öxi hér, ykist þjófum nú bæði víl og ádrepa. Hlaupa, hvað, fjall."},
    {"cy", "Parciais fy jac codi baw hud llawn dŵr ger tŷ Mabon. Llanelli, chwech, ffordd, rhedeg, bwyd."},
    {"ga", "D'fhuascail Íosa Úrmhac na hÓighe Beannaithe pór Éava agus Ádhaimh. Bhí, chaith, ghabh."},
    {"gd", "Mo mhàthair, an taigh, am bàta, chì mi thu, ghabh, dh'fhalbh."},
    {"eu", "Txoria, zuhaitza, etxea, gaztelania, euskara, ñabardura, lore."},
    {"sq", "Zemra ime, çka, gjuha, xhami, shqip, ëndrra, llampa, rrush, thikë, dhe, një."},
    {"mt", "Il-ħajja, għażiż, żiemel, ċirasa, ġobon, xemx, qalb."},
    {"tr", "Pijamalı hasta yağız şoföre çabucak güvendi. Öğretmen, ılık."},
    {"az", "Zəfər, jaketini də, papağını da götür, bu axşam hava çox soyuq olacaq. Qız, xalq, ölkə, üzüm."},
    {"tk", "Salam, ýagdaýlaryň nähili? Türkmen dili. Žurnal, şol, çaý, äý, öý, üzüm."},
    {"uz", "Salom, qalaysiz? Men oʻzbekcha gapiraman. Gʻisht, shahar, choy, ming."},
    {"ku", "Silav, tu çawa yî? Ez bi kurdî diaxivim. Şev, xwe, qelem, êvar, ûr."},
    {"vi", "Tiếng Việt rất hay. Tôi yêu nước Việt Nam. Nghĩa, người, đường, ăn, cây, ông, ơn, ưa, khỏe, phở, tr."},
    {"id", "Apa kabar? Saya berbicara bahasa Indonesia. Nyanyi, ngarai, syukur, khusus."},
    {"ms", "Apa khabar? Saya bercakap bahasa Melayu. Nyanyi, ngarai, syukur."},
    {"mi", "Kia ora, kei te pēhea koe? Whānau, ngā, wharenui."},
    {"haw", "Aloha, pehea ʻoe? ʻŌlelo Hawaiʻi, mahalo, wai."},
    {"sw", "Habari yako? Ninazungumza Kiswahili. Ng'ombe, nyumba, dhahabu, ghali, thelathini."},
    {"tn", "Dumela, o tsogile jang? Ke bua Setswana. Tlhaloganyo, kgomo."},
    {"om", "Akkam jirta? Afaan Oromoo nan dubbadha. Dhugaa, chaappaa, xaafii, qalbii, nyaata."},
    {"qu", "Allillanchu? Ñuqaqa runasimita rimani. Qhapaq, ch'aki, k'anchay."},
    {"quc", "Utz awach'? K'iche' ch'ab'al, tz'ib', q'ij."},
    {"gn", "Mba'éichapa? Che añe'ẽ guaraníme. Ỹ, ũ, ã, mbarakaja."},
    {"nci", "Niltze, quen tinemi? Nahuatlahtolli, tlacatl, tzintli, huehue."},
    {"kl", "Aluu, qanoq ippit? Kalaallisut oqalussinnaavunga."},
    {"eo", "Eĥoŝanĝo ĉiuĵaŭde. Ĝi, ĥoro, ŝi, ŭ."},
    {"jbo", "coi rodo mi'e .lojban. xu do klama"},
    {"qya", "Ai! laurië lantar lassi súrinen, yéni únótimë ve rámar aldaron."},
    {"sjn", "Mae govannen, mellon. Ennyn Durin aran Moria."},
    {"yue", "你好，我哋講廣東話。一二三四五六七八九十。食咗飯未呀？今日天氣好好，出去行街。"},
    {"yue-latn-jyutping", "nei5 hou2, ngo5 gong2 gwong2 dung1 waa2. zyu1, coi3, seoi2, jyut6, kwan4, ngaam1. 你好，我哋講廣東話。"},
    {"cmn-latn-pinyin", "Nǐ hǎo, wǒ shuō zhōngwén. Zhè, chī, shì, rè, zài, cí, sì, jī, qù, xué, lǜ."},
};

bool language_matches(std::string_view code, std::string_view language) {
  return language.substr(0, code.size()) == code && (language.size() == code.size() || language[code.size()] == '-');
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The native sample whose code is the voice's identifier ("sit/yue-Latn-jyutping" ->
// "yue-latn-jyutping": both Cantonese voices report the language "yue"), else the
// longest code matching the voice's language.
const NativeSample* native_sample(const VoiceInfo& voice) {
  const std::string tail = lower(voice.identifier.substr(voice.identifier.rfind('/') + 1));
  for (const auto& sample : kNativeSamples)
    if (sample.language == tail) return &sample;
  const std::string_view language = voice.languages.empty() ? std::string_view{} : voice.languages.front();
  const NativeSample* best = nullptr;
  for (const auto& sample : kNativeSamples)
    if (language_matches(sample.language, language) && (!best || sample.language.size() > best->language.size()))
      best = &sample;
  return best;
}

std::string sample_for(const VoiceInfo& voice) {
  const NativeSample* native = native_sample(voice);
  return native ? std::string(native->text) + " " + std::string(kCommonSample) : std::string(kCommonSample);
}

std::string describe(const VoiceInfo& voice) {
  return voice.identifier + " (" + (voice.languages.empty() ? std::string("?") : voice.languages.front()) + ")";
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : " ") + (item.empty() ? std::string("\"\"") : item);
  return out;
}

struct VoiceRun {
  const VoiceInfo* voice = nullptr;
  std::string error;                       // the request failed
  std::vector<std::string> unmapped;       // from the engine's outcome
  std::uint64_t unaligned = 0;             // phoneme events without a synthesizer start to pair with
  std::map<std::string, int> phonemes;     // sounding phonemes (pauses left out) and counts
};

VoiceRun speak_in(const VoiceInfo& voice) {
  VoiceRun run;
  run.voice = &voice;
  SpeechRequest request;
  request.voice = voice.identifier;
  request.text = sample_for(voice);
  request.rate_wpm = 300;  // shorter audio; phonemes are the same
  try {
    const test::Rendered rendered = test::render(std::move(request));
    if (rendered.outcome.end != SynthesisOutcome::End::completed)
      run.error = "synthesis did not complete: " + rendered.outcome.error;
    run.unmapped = rendered.outcome.unmapped;
    run.unaligned = rendered.outcome.unaligned;
    for (const auto& chunk : rendered.chunks)
      for (const auto& p : chunk.phonemes)
        if (!p.is_pause()) ++run.phonemes[p.ipa];
  } catch (const std::exception& e) {
    run.error = e.what();
  }
  return run;
}

// Each voice is spoken once per test binary; both test cases share the runs.
const std::vector<VoiceRun>& all_runs() {
  static const std::vector<VoiceRun> runs = [] {
    std::vector<VoiceRun> out;
    for (const auto& voice : test::shared_engine().voices()) out.push_back(speak_in(voice));
    return out;
  }();
  return runs;
}

std::string visemes_of(const MappedPhoneme& mapped) {
  std::string out;
  for (Viseme v : mapped.visemes) out += (out.empty() ? "" : "+") + std::string(viseme_name(v));
  switch (mapped.kind) {
    case MappedPhoneme::Kind::pause: return "pause";
    case MappedPhoneme::Kind::dropped: return "dropped";
    case MappedPhoneme::Kind::unknown: return "UNKNOWN(" + out + ")";
    case MappedPhoneme::Kind::mapped: return out;
  }
  return out;
}

}  // namespace

TEST_CASE("every installed voice speaks its sample and the mapping knows every phoneme it emits") {
  const auto& voices = test::shared_engine().voices();
  REQUIRE(voices.size() > 1);
  const auto& runs = all_runs();

  std::vector<std::string> unmapped_lines, silent_lines, error_lines, unaligned_lines;
  std::set<std::string> distinct;
  for (const auto& run : runs) {
    for (const auto& [ipa, count] : run.phonemes) distinct.insert(ipa);
    if (!run.error.empty()) error_lines.push_back(describe(*run.voice) + ": " + run.error);
    if (!run.unmapped.empty()) unmapped_lines.push_back(describe(*run.voice) + ": " + joined(run.unmapped));
    if (run.error.empty() && run.phonemes.empty()) silent_lines.push_back(describe(*run.voice));
    if (run.unaligned > 0)
      unaligned_lines.push_back(describe(*run.voice) + ": " + std::to_string(run.unaligned) + " phoneme events");
  }
  INFO(runs.size() << " voices, " << distinct.size() << " distinct phoneme symbols");

  const auto report = [](const char* title, const std::vector<std::string>& lines) {
    std::ostringstream out;
    out << title;
    for (const auto& line : lines) out << "\n  " << line;
    return out.str();
  };
  if (!error_lines.empty()) FAIL_CHECK(report("voices that could not speak their sample:", error_lines));
  if (!silent_lines.empty()) FAIL_CHECK(report("voices whose sample produced no phonemes:", silent_lines));
  if (!unmapped_lines.empty())
    FAIL_CHECK(report("phonemes the viseme mapping cannot map, by voice:", unmapped_lines));
  // eSpeak NG's phoneme starts (output hooks) and its PHONEME events pair one to one, once
  // repeated starts are dropped, in every voice: the engine's boundaries rest on that.
  if (!unaligned_lines.empty())
    FAIL_CHECK(report("voices whose phoneme events did not all pair with a synthesizer start:", unaligned_lines));
  SUCCEED("every voice mapped every phoneme, and every phoneme event paired with its start");
}

TEST_CASE("the coverage check can fail: unknown symbols are reported, per voice") {
  const VisemeMapping& mapping = test::shipped_mapping();
  // ʭ (bidental percussive) is in no eSpeak NG phoneme table and not in the mapping.
  CHECK(mapping.map("ʭ", "en-us").kind == MappedPhoneme::Kind::unknown);
  CHECK(mapping.map("ʭ", "ru").kind == MappedPhoneme::Kind::unknown);

  // The builder, as the engine drives it, lists such a symbol once in `unmapped`.
  const std::string text = "x";
  TimelineBuilder builder(mapping, "en-us", text, false, 22050);
  const EngineEvent events[] = {
      {EngineEvent::Type::phoneme, 0, 1, 0, "t"},
      {EngineEvent::Type::phoneme, 100, 1, 0, "ʭ"},
      {EngineEvent::Type::phoneme, 200, 1, 0, "a"},
      {EngineEvent::Type::phoneme, 300, 1, 0, "ʭ"},
      {EngineEvent::Type::phoneme, 400, 1, 0, ""},
  };
  builder.add(events, 500);
  builder.finish(500);
  CHECK(builder.unmapped() == std::vector<std::string>{"ʭ"});

  // And a real voice run does produce phonemes, which are what the coverage check inspects.
  const auto& runs = all_runs();
  const auto en = std::find_if(runs.begin(), runs.end(), [](const VoiceRun& r) {
    return !r.voice->languages.empty() && r.voice->languages.front() == "en-us";
  });
  REQUIRE(en != runs.end());
  CHECK(en->error.empty());
  CHECK(en->phonemes.size() > 20);
  CHECK(en->phonemes.count("k") == 1);  // "quick", "fox"
}

TEST_CASE("phoneme inventory of every voice: each symbol it speaks maps to visemes in its language") {
  // A check on the timelines themselves, apart from the engine's own `unmapped` list: every
  // sounding phoneme that reached a voice's timeline maps, in the voice's language, to one or
  // two visemes. The inventory is printed, for reviewing the mapping.
  const VisemeMapping& mapping = test::shipped_mapping();
  std::map<std::string, std::set<std::string>> voices_of;
  std::vector<std::string> unmapped_lines;
  for (const auto& run : all_runs()) {
    const std::string language = run.voice->languages.empty() ? "" : run.voice->languages.front();
    std::string line = describe(*run.voice) + ":", wrong;
    for (const auto& [ipa, count] : run.phonemes) {
      const MappedPhoneme mapped = mapping.map(ipa, language);
      line += " " + ipa + "=" + visemes_of(mapped);
      voices_of[ipa].insert(language);
      if (mapped.kind != MappedPhoneme::Kind::mapped || mapped.visemes.empty() || mapped.visemes.size() > 2)
        wrong += " " + ipa + "=" + visemes_of(mapped);
    }
    std::printf("%s\n", line.c_str());
    if (!wrong.empty()) unmapped_lines.push_back(describe(*run.voice) + ":" + wrong);
  }
  std::printf("\n%zu distinct symbols\n", voices_of.size());
  for (const auto& [ipa, languages] : voices_of) {
    std::printf("%s\t%zu\t", ipa.c_str(), languages.size());
    for (const auto& l : languages) std::printf("%s ", l.c_str());
    std::printf("\n");
  }
  CHECK(voices_of.size() > 50);  // the voices spoke an inventory worth checking
  std::ostringstream report;
  for (const auto& line : unmapped_lines) report << "\n  " << line;
  INFO("symbols of a voice's timeline that its language does not map to one or two visemes:" << report.str());
  CHECK(unmapped_lines.empty());
}
