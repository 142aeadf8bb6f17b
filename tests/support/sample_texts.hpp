#pragma once
// Texts the tests speak.
namespace avspeech::test {

// 231 words of ordinary English prose with commas, full stops and a question.
inline constexpr const char* kParagraph =
    "The old lighthouse stood at the edge of the cliff, its white paint peeling in long strips. "
    "Every evening, just before sunset, the keeper climbed the spiral stairs to light the lamp. "
    "He had done this for thirty years, through storms and calm, through winters so cold that the "
    "windows froze from the inside. Ships passing in the night relied on that steady beam to find "
    "their way past the rocks. Nobody in the village could remember a time when the light had failed. "
    "One autumn, a young woman arrived with a suitcase and a notebook, asking questions about the "
    "history of the coast. She wanted to know why the lighthouse had been built in such a remote place, "
    "and who had chosen the spot. The keeper invited her in for tea and showed her the logbooks, "
    "stacked in neat piles on the wooden shelves. Each page recorded the weather, the passing vessels, "
    "and the small repairs that kept the machinery running. Was it lonely, she asked, living so far from "
    "everyone? He smiled and pointed at the window, where the sea stretched out to the horizon. "
    "Never, he said, because the ocean is always talking. She stayed for a week, filling her notebook "
    "with stories of shipwrecks, rescues and strange lights seen far out on the water. When she left, "
    "she promised to return, and the following spring a small book appeared in the village shop, "
    "with a drawing of the lighthouse on its cover.";

// Four languages' letters in 24 bytes of UTF-8: two- and three-byte characters, for fragments
// that split characters.
inline constexpr const char* kMultiByteText = "Grüße, 東京. Ça va?";

}  // namespace avspeech::test
