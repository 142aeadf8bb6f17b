#pragma once
// eSpeak NG 1.51 loses an SSML <mark/> that follows a full stop ("One.<mark name="m"/> Two."
// and "One. <mark name="m"/>Two." report no MARK event), though it keeps one after "?", "!",
// ",", ";", ":" or "...", and one at the end of the text. speech-dispatcher puts its resume
// marks exactly there, after every sentence. Moved in front of the stop ("One<mark
// name="m"/>. Two."), such a mark is reported, at the end of the sentence's sound. Only where
// more text follows: a stop after a tag at the end would be read out as a word. The text keeps its length and every word its
// place (only the stop and the spaces move), so the text positions of the words still hold.
#include <string>
#include <string_view>

namespace avspeech {

std::string marks_before_full_stops(std::string_view ssml);

}  // namespace avspeech
