#include "bench/engine/texts.hpp"

#include <array>
#include <cctype>
#include <cstdint>
#include <string_view>

namespace avspeech::bench {

const std::string& sentence_text() {
  static const std::string text = "First, a few practice questions.";
  return text;
}

const std::string& paragraph_text() {
  static const std::string text =
      "Every morning, the small harbor town wakes up slowly. Fishermen check their nets while the sky turns "
      "from grey to pale blue, and the baker opens his shop before anyone else is awake. By seven o'clock, the "
      "smell of fresh bread drifts along the narrow streets, past the painted doors and the quiet church. "
      "Children walk to school in little groups, laughing and arguing about the games they played the night "
      "before. Their teacher, a patient woman who has lived here all her life, waits at the gate with a cup of "
      "coffee in her hand. She knows every family by name, and she remembers when the parents of these "
      "children were pupils themselves. Later in the day, visitors arrive on the ferry. They take photographs "
      "of the boats, buy postcards, and ask the shopkeepers for directions to the lighthouse on the hill. Some "
      "of them stay only for an hour; others fall in love with the place and return every summer. When the "
      "evening comes, the wind changes direction and the water grows calm. Lights appear in the windows one by "
      "one, and the sound of music drifts from the tavern near the pier. Old men sit on the benches outside, "
      "talking about the weather, the price of fish, and the storms they survived when they were young. Nobody "
      "hurries. Why would they? Here, time seems to move at the pace of the tides, steady and patient, as it "
      "always has.";
  return text;
}

std::string long_text(std::size_t min_words) {
  static constexpr std::array<std::string_view, 32> sentences = {
      "The committee met on a rainy Tuesday to discuss the new library.",
      "Have you ever wondered why the sky looks blue in the afternoon?",
      "She packed apples, cheese, bread, and a thermos of hot tea for the journey.",
      "What a wonderful surprise!",
      "The engineer explained, slowly and carefully, how the bridge would carry the weight of the trains.",
      "Nobody knew where the old map had come from, or who had drawn it.",
      "Please close the window before you leave the room.",
      "Is this the road that leads to the village by the river?",
      "Thunder rolled across the valley, and the horses grew restless in their stalls.",
      "He practiced the violin every evening, even when his fingers ached.",
      "The museum opens early on weekends, but it closes at noon on holidays.",
      "Why did the train stop in the middle of the forest?",
      "Quickly, gather the children and bring them inside!",
      "A thin layer of frost covered the garden, the fences, and the roofs of the sheds.",
      "The doctor listened to his heart, nodded, and wrote a short note.",
      "Our neighbors planted tomatoes, beans, peppers, and a row of tall sunflowers.",
      "Could you tell me the time, please?",
      "The river was wide and slow, and its water reflected the clouds like a mirror.",
      "After the concert, the musicians packed their instruments and walked home together.",
      "Nothing is more relaxing than a long walk along the beach at sunset.",
      "The students argued about the meaning of the poem until the bell rang.",
      "Where are the keys that I left on the kitchen table this morning?",
      "A small boat drifted past the harbor, its sail torn by the storm.",
      "The baker woke before dawn to prepare the dough for the morning bread.",
      "Look out, the ladder is about to fall!",
      "Every autumn, thousands of birds fly south over the mountains.",
      "The professor smiled, adjusted his glasses, and began the lecture.",
      "Would you rather travel by ship or by plane?",
      "The lamp flickered twice and then went out, leaving the hall in darkness.",
      "They built the cabin themselves, using timber from the hills behind the lake.",
      "Patience, my friend, is the most useful tool in any workshop.",
      "In the distance, church bells announced the beginning of the festival.",
  };
  std::string out;
  std::size_t words = 0;
  // A fixed linear congruential sequence: the same order on every machine and library.
  std::uint32_t state = 20261214;
  std::size_t previous = sentences.size();
  while (words < min_words) {
    state = state * 1664525u + 1013904223u;
    std::size_t pick = (state >> 8) % sentences.size();
    if (pick == previous) pick = (pick + 1) % sentences.size();
    previous = pick;
    if (!out.empty()) out += ' ';
    out += sentences[pick];
    words += count_words(std::string(sentences[pick]));
  }
  return out;
}

std::size_t count_words(const std::string& text) {
  std::size_t words = 0;
  bool in_word = false;
  for (const char c : text) {
    const bool space = std::isspace(static_cast<unsigned char>(c)) != 0;
    if (!space && !in_word) ++words;
    in_word = !space;
  }
  return words;
}

}  // namespace avspeech::bench
