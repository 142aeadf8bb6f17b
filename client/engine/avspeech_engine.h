/* The avspeech display engine behind a plain C interface: one engine for every display
 * (avspeech-display natively, the browser page compiled to WebAssembly, Python through
 * ctypes), so that the protocol's rules (hello, refusal, the clock exchange with its warm-up
 * and schedule, the timeline's late-join rules), the mapping of messages onto the display
 * model, motion, expression, captions and the drawn face are written once, in C++
 * (client/core, client/engine).
 *
 * The engine has no socket, thread or clock of its own. Its host moves the bytes and says
 * what time it is: every time is an int64 count of nanoseconds on the host's steady clock
 * ("local"), server times are the server's nanoseconds. Messages are the protocol's JSON
 * form (docs/protocol.md 2.2: one canonical protobuf-JSON Envelope per JSON line on TCP,
 * without its newline, or per WebSocket text message).
 *
 * Every call catches what goes wrong and keeps its message for avs_engine_error(): a bad
 * message, a bad argument or a NULL engine never takes the host down. Strings are UTF-8
 * and NUL-terminated; a returned pointer is the engine's and stays valid until the next
 * call on the same engine that returns one of its kind. One engine is not thread-safe: a
 * host with several threads serialises its calls.
 *
 * This interface only grows: a change that is not an addition says so in its commit.
 */
#ifndef AVSPEECH_ENGINE_H
#define AVSPEECH_ENGINE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct avs_engine avs_engine;

/* config_json: a JSON object; every key may be left out.
 *   "face":   the face as text (what avspeechd serves at GET /face/NAME and
 *             common/animation/face_text.hpp writes); absent: data/faces/default.json,
 *             found as every program finds its data files ($AVSPEECH_DATA, the installed
 *             or the source tree's data/), in native builds; the WebAssembly build needs it
 *   "motion": the motion model's name ("coarticulation", "spring", "keyed", "step")
 *   "still":  true: the head and eyes stay straight ahead and blinks come on the rest
 *             schedule alone (the face's life off; default false)
 *   "role":   "ROLE_DISPLAY" (default) or another Role name of the protocol
 *   "name":   the client name said in the hello; "token": the hello's token
 *   "kept_utterances": how many recent timelines the model keeps (default 8)
 *   "clock":  {"keep": true (exchange clocks at the estimator's cadence),
 *              "warm_up": true (a throw-away request before each exchange),
 *              and any of the clock estimator's options, whose values and reasons
 *              are in data/clock/estimator.json (compiled in), by that file's names:
 *              "window", "burst_samples", "burst_interval_ms", "interval_ms",
 *              "unsettled_interval_ms", "settled_bound_us", "max_drift_ppm",
 *              "drift_min_span_s", "drift_max_uncertainty_ppm", "slew_ppm",
 *              "step_threshold_ms"}
 * An unknown key is an error.
 * Never returns NULL: a bad configuration gives an engine whose avs_engine_error() says why
 * and whose other calls do nothing. */
avs_engine* avs_engine_create(const char* config_json);
void avs_engine_destroy(avs_engine* engine);
/* "" when fine; otherwise the last error's message. */
const char* avs_engine_error(const avs_engine* engine);

/* The transport is up: the engine forgets the last connection's protocol state and queues
 * its Hello (and, with clock.keep, the first clock exchange). */
void avs_engine_connected(avs_engine* engine, int64_t local_ns);
/* The transport is down: nothing is heard, the face rests. */
void avs_engine_disconnected(avs_engine* engine, int64_t local_ns);

/* One whole message as received, stamped with when it arrived (as early as the host knows:
 * the kernel's receive stamp where it has one; t4 of a clock reply). 0: taken; -1: refused
 * (not JSON, not an Envelope, a client's message, a refusal of the hello): the reason is in
 * avs_engine_error(), and the engine stays usable. */
int avs_engine_receive(avs_engine* engine, const char* bytes, size_t length, int64_t received_local_ns);

/* The next message to send now, copied into buffer (JSON, no newline): its length, or 0
 * when nothing is due. A clock request is stamped now_local_ns (t1), so call this as close
 * to the write as possible, and send each message before asking for the next (a clock
 * exchange is two: the warm-up, then the real request). A message longer than capacity is
 * kept, nothing is copied, and its length is returned: call again with a larger buffer. */
size_t avs_engine_take_outgoing(avs_engine* engine, int64_t now_local_ns, char* buffer, size_t capacity);
/* The local instant at which take_outgoing will next have something: INT64_MIN when it has
 * something now, INT64_MAX when nothing is scheduled. */
int64_t avs_engine_next_wake_ns(const avs_engine* engine);

/* Queues a request (the Request's JSON without its id, e.g. {"calibrate":{"clicks":3}}) with
 * a fresh id; returns the id, or 0 on error. Its answer comes back as an event. */
uint64_t avs_engine_request(avs_engine* engine, const char* request_json);

/* The connection's news for the host, oldest first, one JSON object per call, "" when there
 * is none: {"welcome": Welcome}, {"refused": Error}, or {"message": Envelope} for every
 * received message other than a clock reply and a timeline chunk (Results, Errors, anchors,
 * expressions, events). At most 1024 wait; older ones are dropped. */
const char* avs_engine_next_event(avs_engine* engine);

/* The state at a local instant, as one JSON object:
 *   "connection": "connecting" | "connected" | "disconnected"
 *   "clock": {"ready", "server_ns", "offset_ns", "settled", "offset_moved_ns", "round_trip_ns", "error_bound_ns"}
 *   "utterance", "position" (fractional samples), "state" (the PlaybackState's protocol name),
 *   "sample_rate", "phoneme" (IPA or null), "viseme" (name), "word" (text or null),
 *   "expression": {"emotion", "intensity"}
 *   "pose": {parameter name: value, ...} (every face parameter)
 *   "overlay": {"caption": [{"text", "highlighted"}, ...] (the runs to draw one after the
 *               other, spaces included), "phoneme", "viseme", "status"}
 * Valid until the next call of avs_engine_view_json or avs_engine_view_at_server_json. */
const char* avs_engine_view_json(avs_engine* engine, int64_t local_ns);
/* The same at a server instant, by the anchor and timeline rules alone (no clock; the clock
 * fields are 0): for replaying recorded sessions. */
const char* avs_engine_view_at_server_json(avs_engine* engine, int64_t server_ns);
/* The frames-per-second figure the overlay's status line shows (the host measures it). */
void avs_engine_set_frame_rate(avs_engine* engine, double fps);

/* A photo face's picture (the face text names only its file): the file's bytes, PNG or JPEG,
 * as avspeechd serves them at GET /face/NAME/image. Until it is given, a photo face draws
 * nothing (avs_engine_frame returns NULL). 1 on success, 0 on error (avs_engine_error). */
int avs_engine_photo(avs_engine* engine, const uint8_t* bytes, size_t length);
/* The face drawn for the frame at a local instant: RGBA, width * height * 4 bytes, rows of
 * width * 4; NULL on error. Valid until the next avs_engine_frame or avs_engine_paint_pose. */
const uint8_t* avs_engine_frame(avs_engine* engine, int64_t local_ns, int width, int height);
/* The face for a given pose (count doubles in the order of avs_engine_pose_names), without
 * speech: for comparing one display's drawing with another's. */
const uint8_t* avs_engine_paint_pose(avs_engine* engine, const double* pose, size_t count, int width, int height);
/* steady != 0: avs_engine_frame draws the head straight and still (the eyes still look):
 * for lip reading, where a moving head would move the mouth being watched. Off at first. */
void avs_engine_set_steady_head(avs_engine* engine, int steady);
/* The face parameters' names, in pose order, as a JSON array. */
const char* avs_engine_pose_names(avs_engine* engine);
/* The frame at a local instant as one line of the display's --frame-log (no newline). */
const char* avs_engine_frame_log_line(avs_engine* engine, int64_t local_ns);

/* What became of the last timeline chunk received: "started", "extended", "repeated",
 * "gap", "invalid"; "" when the last message was not a timeline chunk. */
const char* avs_engine_last_chunk_outcome(const avs_engine* engine);
/* What the model knows of an utterance's timeline, as JSON: null when it knows none, else
 * {"utterance", "sample_rate", "covered_end", "finished", "phonemes": [...], "visemes":
 * [...], "words": [...]} (items as in the protocol's TimelineChunk, numbers as numbers). */
const char* avs_engine_timeline_json(avs_engine* engine, uint64_t utterance);

#ifdef __cplusplus
}
#endif

#endif /* AVSPEECH_ENGINE_H */
