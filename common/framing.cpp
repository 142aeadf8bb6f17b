#include "common/framing.hpp"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/unknown_field_set.h>
#include <google/protobuf/util/json_util.h>

#include "common/utf8.hpp"

namespace avspeech {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::UnknownField;
using google::protobuf::UnknownFieldSet;

// protobuf refuses a message whose string field is not UTF-8 without saying which: this
// reads the frame field by field against the schema and names the first such field
// ("request.speak.text"), or returns nothing when the frame is not wire format at all.
std::optional<std::string> invalid_utf8_field(const Descriptor& type, std::string_view bytes, int depth = 0) {
  UnknownFieldSet fields;
  if (depth > 32 || !fields.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) return std::nullopt;
  for (int i = 0; i < fields.field_count(); ++i) {
    const UnknownField& f = fields.field(i);
    const FieldDescriptor* field = type.FindFieldByNumber(f.number());
    if (!field || f.type() != UnknownField::TYPE_LENGTH_DELIMITED) continue;
    if (field->type() == FieldDescriptor::TYPE_STRING && utf8::first_invalid_byte(f.length_delimited()))
      return field->name();
    if (field->type() == FieldDescriptor::TYPE_MESSAGE)
      if (auto inner = invalid_utf8_field(*field->message_type(), f.length_delimited(), depth + 1))
        return field->name() + "." + *inner;
  }
  return std::nullopt;
}

// The id of the request in an Envelope's wire bytes, or 0.
std::uint64_t request_id_in(std::string_view bytes) {
  UnknownFieldSet envelope, request;
  if (!envelope.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) return 0;
  for (int i = 0; i < envelope.field_count(); ++i) {
    const UnknownField& f = envelope.field(i);
    if (f.number() != v1::Envelope::kRequestFieldNumber || f.type() != UnknownField::TYPE_LENGTH_DELIMITED) continue;
    if (!request.ParseFromString(f.length_delimited())) return 0;
    for (int j = 0; j < request.field_count(); ++j)
      if (request.field(j).number() == v1::Request::kIdFieldNumber && request.field(j).type() == UnknownField::TYPE_VARINT)
        return request.field(j).varint();
  }
  return 0;
}

void check_limit(std::size_t max_message_bytes) {
  if (max_message_bytes == 0 || max_message_bytes > FrameDecoder::kMaxLimit)
    throw std::invalid_argument("a message size limit must be 1.." + std::to_string(FrameDecoder::kMaxLimit) +
                                " bytes, not " + std::to_string(max_message_bytes));
}

google::protobuf::util::JsonPrintOptions print_options() {
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = false;
  o.preserve_proto_field_names = false;  // canonical lowerCamelCase names
  return o;
}

}  // namespace

void append_frame(const google::protobuf::Message& message, WireFormat format, std::string& out) {
  if (format == WireFormat::json) {
    std::string json;
    (void)google::protobuf::util::MessageToJsonString(message, &json, print_options());
    out += json;
    out += '\n';
    return;
  }
  const std::size_t size = message.ByteSizeLong();
  google::protobuf::io::StringOutputStream stream(&out);
  google::protobuf::io::CodedOutputStream coded(&stream);
  coded.WriteVarint32(static_cast<std::uint32_t>(size));
  message.SerializeWithCachedSizes(&coded);
}

std::string encode_frame(const google::protobuf::Message& message, WireFormat format) {
  std::string out;
  append_frame(message, format, out);
  return out;
}

std::string encode_message(const google::protobuf::Message& message, WireFormat format) {
  std::string out;
  if (format == WireFormat::json) (void)google::protobuf::util::MessageToJsonString(message, &out, print_options());
  else message.SerializeToString(&out);
  return out;
}

FrameDecoder::FrameDecoder(std::size_t max_message_bytes) : max_message_bytes_(max_message_bytes) {
  check_limit(max_message_bytes);
}

void FrameDecoder::set_max_message_bytes(std::size_t max_message_bytes) {
  check_limit(max_message_bytes);
  max_message_bytes_ = max_message_bytes;
}

void FrameDecoder::feed(std::string_view bytes) {
  if (failed_) return;
  compact();
  buffer_.append(bytes);
  if (format_ || buffer_.size() - consumed_ < 1) return;
  // A JSON line starts with '{' and then '"', '}', a space or a tab. A binary frame can
  // start with '{' too (a 123-byte body), but then a field tag follows: hello's is 0x0A,
  // a line feed, which a one-line JSON message cannot have there.
  const char first = buffer_[consumed_];
  if (first != '{') {
    format_ = WireFormat::binary;
  } else if (buffer_.size() - consumed_ >= 2) {
    const char second = buffer_[consumed_ + 1];
    const bool json = second == '"' || second == '}' || second == ' ' || second == '\t';
    format_ = json ? WireFormat::json : WireFormat::binary;
  }
}

void FrameDecoder::compact() {
  if (consumed_ > 0 && consumed_ * 2 >= buffer_.size()) {
    buffer_.erase(0, consumed_);
    consumed_ = 0;
  }
}

FrameDecoder::Result FrameDecoder::too_large(std::string error) {
  return {Result::Kind::fatal, std::move(error), v1::ERROR_TOO_LARGE};
}

FrameDecoder::Result FrameDecoder::next(v1::Envelope& out) {
  if (failed_) return {Result::Kind::fatal, "the connection's framing was already lost"};
  if (!format_) return {};
  Result r = *format_ == WireFormat::json ? next_json(out) : next_binary(out);
  if (r.kind == Result::Kind::fatal) failed_ = true;
  return r;
}

FrameDecoder::Result FrameDecoder::next_binary(v1::Envelope& out) {
  // A varint is at most 10 bytes; the limit makes 5 enough (sizes below 2^32).
  std::uint64_t size = 0;
  std::size_t i = consumed_;
  int shift = 0;
  for (;; ++i, shift += 7) {
    if (i >= buffer_.size()) return {};
    if (shift >= 64 || i - consumed_ >= 10) return {Result::Kind::fatal, "malformed length prefix"};
    const auto byte = static_cast<std::uint8_t>(buffer_[i]);
    size |= static_cast<std::uint64_t>(byte & 0x7F) << shift;
    if ((byte & 0x80) == 0) break;
  }
  if (size > max_message_bytes_)
    return too_large("message of " + std::to_string(size) + " bytes is over the limit of " +
                     std::to_string(max_message_bytes_));
  const std::size_t body = i + 1;
  if (buffer_.size() - body < size) return {};
  consumed_ = body + static_cast<std::size_t>(size);
  return parse(std::string_view(buffer_.data() + body, static_cast<std::size_t>(size)), WireFormat::binary, out);
}

FrameDecoder::Result FrameDecoder::parse(std::string_view message, WireFormat format, v1::Envelope& out) {
  out.Clear();
  if (format == WireFormat::binary) {
    if (out.ParseFromArray(message.data(), static_cast<int>(message.size()))) return {Result::Kind::message, {}};
    if (const auto field = invalid_utf8_field(*v1::Envelope::descriptor(), message)) {
      const std::uint64_t id = request_id_in(message);
      return {Result::Kind::bad_message, *field + " is not valid UTF-8",
              id != 0 ? v1::ERROR_INVALID_ARGUMENT : v1::ERROR_BAD_MESSAGE, id};
    }
    return {Result::Kind::bad_message, "message does not parse as avspeech.v1.Envelope"};
  }
  // Unknown names are refused, not skipped: JSON is typed by people, and a misspelt field
  // or enum value should say so rather than be ignored.
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  if (const auto bad = utf8::first_invalid_byte(message)) {
    // Not UTF-8, so not JSON; but if it is a request once the bad bytes are blanked out, the
    // error is that request's invalid argument, and names its id.
    std::string blanked(message);
    for (auto at = utf8::first_invalid_byte(blanked); at; at = utf8::first_invalid_byte(blanked)) blanked[*at] = '?';
    const std::string error = "the line is not valid UTF-8 (byte " + std::to_string(*bad) + ")";
    if (google::protobuf::util::JsonStringToMessage(blanked, &out, options).ok() && out.has_request() &&
        out.request().id() != 0)
      return {Result::Kind::bad_message, error, v1::ERROR_INVALID_ARGUMENT, out.request().id()};
    return {Result::Kind::bad_message, error};
  }
  const auto status = google::protobuf::util::JsonStringToMessage(std::string(message), &out, options);
  if (!status.ok()) return {Result::Kind::bad_message, "invalid JSON Envelope: " + std::string(status.message())};
  return {Result::Kind::message, {}};
}

FrameDecoder::Result FrameDecoder::next_json(v1::Envelope& out) {
  const std::size_t newline = buffer_.find('\n', consumed_);
  if (newline == std::string::npos) {
    if (buffer_.size() - consumed_ > max_message_bytes_)
      return too_large("JSON line is over the limit of " + std::to_string(max_message_bytes_) + " bytes");
    return {};
  }
  const std::string_view line(buffer_.data() + consumed_, newline - consumed_);
  consumed_ = newline + 1;
  if (line.size() > max_message_bytes_)  // however much of it one read brought: always fatal
    return too_large("JSON line is over the limit of " + std::to_string(max_message_bytes_) + " bytes");
  if (line.find_first_not_of(" \t\r") == std::string_view::npos) return next_json(out);  // blank line
  return parse(line, WireFormat::json, out);
}

}  // namespace avspeech
