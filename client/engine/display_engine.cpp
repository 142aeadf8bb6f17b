#include "client/engine/display_engine.hpp"

#include <limits>
#include <stdexcept>

namespace avspeech::engine {
namespace {

// Events the host has not taken: beyond this, the oldest go (a host that never asks).
constexpr std::size_t kMaxEvents = 1024;

}  // namespace

const char* outcome_name(ChunkOutcome outcome) {
  switch (outcome) {
    case ChunkOutcome::started: return "started";
    case ChunkOutcome::extended: return "extended";
    case ChunkOutcome::repeated: return "repeated";
    case ChunkOutcome::gap: return "gap";
    case ChunkOutcome::invalid: return "invalid";
  }
  return "invalid";
}

DisplayEngine::DisplayEngine(animation::FaceModel face, const EngineConfig& config)
    : face_(std::move(face)),
      motion_(animation::make_motion_model(config.motion, face_)),
      composer_(*motion_, life::LifeLayer(config.still)),
      model_(config.kept_utterances, config.clock),
      clock_(config.exchange),
      role_(config.role),
      name_(config.name),
      token_(config.token) {}

void DisplayEngine::connected(std::int64_t) {
  outgoing_.clear();
  welcomed_ = false;
  failure_.clear();
  last_outcome_.reset();
  model_.on_connecting();
  outgoing_.push_back(hello_json(role_, name_, token_));
  clock_.connected();
}

void DisplayEngine::disconnected(std::int64_t) {
  outgoing_.clear();
  welcomed_ = false;
  clock_ = ClockExchange(clock_.options());  // no exchange until the next connection
  model_.on_disconnected();
}

Json DisplayEngine::parse(std::string_view message) {
  Json parsed = Json::parse(message.begin(), message.end(), nullptr, false);
  if (parsed.is_discarded()) throw std::invalid_argument("not JSON: " + std::string(message.substr(0, 80)));
  return parsed;
}

void DisplayEngine::event(Json news) {
  events_.push_back(std::move(news));
  while (events_.size() > kMaxEvents) events_.pop_front();
}

std::optional<Json> DisplayEngine::next_event() {
  if (events_.empty()) return std::nullopt;
  Json e = std::move(events_.front());
  events_.pop_front();
  return e;
}

void DisplayEngine::on_welcome(const Json& welcome) {
  welcomed_ = true;
  // A (re)started server: its utterances and audio clock are new.
  model_.on_connected();
  const Json& w = welcome;
  if (const auto rate = w.find("sampleRate"); rate != w.end() && rate->is_number_integer())
    sample_rate_ = rate->get<int>();
  model_.set_life_seed(uint64_field(w, "lifeSeed"));
  if (const auto status = w.find("status"); status != w.end() && status->is_object())
    if (const auto e = status->find("expression"); e != status->end() && e->is_object())
      model_.set_expression(expression_from_json(*e));
  if (const auto status = w.find("status"); status != w.end() && status->is_object())
    if (const auto l = status->find("look"); l != status->end() && l->is_object()) model_.set_look(look_from_json(*l));
}

void DisplayEngine::receive(const Json& message, std::int64_t received_ns) {
  if (!failure_.empty()) throw std::invalid_argument("the connection has failed: " + failure_);
  const EnvelopeField field = envelope_field(message);
  const Json& m = *field.value;
  last_outcome_.reset();
  if (field.name == "clockReply") {
    const auto warm_up = clock_.answer(clock_reply_t1(m));
    if (warm_up && !*warm_up) model_.add_clock_sample(clock_sample_from_json(m, received_ns));
    return;  // ours, or a reply to a request another client made: nothing for the display
  }
  if (field.name == "timeline") {
    TimelineMessage t;
    try {
      t = timeline_from_json(m);
    } catch (const std::invalid_argument&) {
      last_outcome_ = ChunkOutcome::invalid;  // ignored, like any chunk that does not fit the model
      throw;
    }
    last_outcome_ = model_.add_timeline(t.utterance, t.sample_rate, t.chunk);
    return;
  }
  if (field.name == "hello" || field.name == "request" || field.name == "clockRequest") {
    failure_ = "the server sent a client's message";
    throw std::invalid_argument(failure_);
  }
  if (field.name == "welcome" && !welcomed_) {
    on_welcome(m);
    event(Json{{"welcome", m}});
    return;
  }
  if (field.name == "error" && !welcomed_) {
    failure_ = "refused: " + error_message(m);
    event(Json{{"refused", m}});
    throw std::invalid_argument(failure_);
  }
  if (field.name == "anchor") model_.add_anchor(anchor_from_json(m));
  if (field.name == "expression") model_.set_expression(expression_from_json(m));
  if (field.name == "look") model_.set_look(look_from_json(m));
  event(Json{{"message", message}});
}

const std::string* DisplayEngine::peek_outgoing(std::int64_t now_ns) {
  clock_.tick(now_ns);
  // A clock request goes in a write of its own, after what waits (the warm-up, then the
  // real one next), stamped as late as it can be.
  if (outgoing_.empty())
    if (const auto due = clock_.take_due(now_ns, [this] { return model_.next_clock_interval(); }))
      outgoing_.push_back(clock_request_json(due->t1));
  return outgoing_.empty() ? nullptr : &outgoing_.front();
}

std::optional<std::string> DisplayEngine::take_outgoing(std::int64_t now_ns) {
  const std::string* next = peek_outgoing(now_ns);
  if (!next) return std::nullopt;
  std::string out = std::move(outgoing_.front());
  outgoing_.pop_front();
  return out;
}

std::int64_t DisplayEngine::next_wake_ns() const {
  if (!outgoing_.empty() || clock_.due()) return std::numeric_limits<std::int64_t>::min();
  return clock_.next_tick_ns().value_or(std::numeric_limits<std::int64_t>::max());
}

std::uint64_t DisplayEngine::request(const Json& request) {
  outgoing_.push_back(request_json(request, next_request_id_));  // a refused one takes no id
  return next_request_id_++;
}

}  // namespace avspeech::engine
