#include "server/web/forwarded_client.hpp"

#include <boost/asio/ip/address.hpp>

namespace avspeech::web {

namespace http = boost::beast::http;

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string_view last_entry(std::string_view list) {
  const auto comma = list.rfind(',');
  return trim(comma == std::string_view::npos ? list : list.substr(comma + 1));
}

// "192.0.2.60", "192.0.2.60:4711", "\"[2001:db8::17]:4711\"", "2001:db8::17" → the address.
std::optional<std::string> address_of(std::string_view node) {
  if (node.size() >= 2 && node.front() == '"' && node.back() == '"') node = node.substr(1, node.size() - 2);
  if (node.starts_with('[')) {
    const auto close = node.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    node = node.substr(1, close - 1);
  } else if (node.find(':') == node.rfind(':') && node.find(':') != std::string_view::npos) {
    node = node.substr(0, node.find(':'));  // IPv4 with a port
  }
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(std::string(node), ec);
  if (ec) return std::nullopt;
  return address.to_string();
}

std::optional<std::string> from_forwarded(std::string_view value) {
  // Elements separated by commas, pairs in an element by semicolons: the last element's for=.
  const std::string_view element = last_entry(value);
  std::size_t at = 0;
  while (at <= element.size()) {
    const auto end = std::min(element.find(';', at), element.size());
    const std::string_view pair = trim(element.substr(at, end - at));
    if (pair.size() > 4 && boost::beast::iequals(boost::beast::string_view(pair.data(), 4), "for="))
      return address_of(pair.substr(4));
    at = end + 1;
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> forwarded_client(const UpgradeRequest& request) {
  std::optional<std::string_view> x_forwarded_for, forwarded;
  for (const auto& field : request) {  // several header lines: the last is the nearest proxy's
    const std::string_view value(field.value().data(), field.value().size());
    if (boost::beast::iequals(field.name_string(), "X-Forwarded-For")) x_forwarded_for = value;
    else if (field.name() == http::field::forwarded) forwarded = value;
  }
  if (x_forwarded_for) return address_of(last_entry(*x_forwarded_for));
  if (forwarded) return from_forwarded(*forwarded);
  return std::nullopt;
}

}  // namespace avspeech::web
