#include "server/web/http_session.hpp"

#include <boost/beast/websocket.hpp>

namespace avspeech::web {

namespace beast = boost::beast;
namespace http = beast::http;

void add_page_headers(http::fields& f) {
  f.set(http::field::server, "avspeechd");
  f.set(http::field::cache_control, "no-cache");
  f.set("Cross-Origin-Opener-Policy", "same-origin");
  f.set("Cross-Origin-Embedder-Policy", "require-corp");
  f.set("Cross-Origin-Resource-Policy", "same-origin");
  f.set("X-Content-Type-Options", "nosniff");
  f.set("Referrer-Policy", "no-referrer");
  f.set("Content-Security-Policy",
        "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; connect-src 'self'; img-src 'self' data:; "
        "style-src 'self'; frame-ancestors 'none'");
}

HttpSession::HttpSession(boost::asio::ip::tcp::socket socket, const StaticFiles& files, const RequestPolicy& policy,
                         std::shared_ptr<PageConnections> pages, UpgradeHandler on_upgrade, HttpLimits limits,
                         Logger& log)
    : stream_(std::move(socket)), files_(files), policy_(policy), pages_(std::move(pages)),
      on_upgrade_(std::move(on_upgrade)), limits_(limits), log_(log) {
  boost::system::error_code ec;
  const auto remote = stream_.socket().remote_endpoint(ec);
  if (!ec) peer_ = remote.address().to_string() + ":" + std::to_string(remote.port());
}

HttpSession::~HttpSession() { pages_->remove(page_id_); }

void HttpSession::start() {
  const auto added = pages_->add(
      peer_,
      [weak = weak_from_this()] {
        if (const auto self = weak.lock()) self->close();
      },
      PageConnections::Clock::now());
  page_id_ = added.id;
  if (!added.pushed_out.empty())
    log_.peer("accept", LogLevel::info,
              "web: closing " + added.pushed_out + ", the idlest of " + std::to_string(pages_->budget()) +
                  " page connections, for " + peer_);
  read();
}

void HttpSession::close() {
  beast::error_code ignored;
  stream_.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_both, ignored);
  stream_.close();  // what it had pending ends (aborted), and the session with it
}

void HttpSession::read() {
  pages_->waiting(page_id_, PageConnections::Clock::now());
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(limits_.max_header_bytes));
  parser_->body_limit(0);  // GET and HEAD only: a body is refused
  stream_.expires_after(limits_.request_timeout);
  http::async_read(stream_, buffer_, *parser_,
                   [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_request(ec); });
}

void HttpSession::on_request(beast::error_code ec) {
  if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == boost::asio::error::operation_aborted) {
    beast::error_code ignored;
    stream_.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ignored);
    return;
  }
  if (ec) {
    log_.debug("web " + peer_ + ": " + ec.message());
    if (ec == http::error::header_limit || ec == http::error::body_limit)
      return refuse(http::status::payload_too_large, "request too large");
    return refuse(http::status::bad_request, "bad request");
  }
  pages_->busy(page_id_);
  UpgradeRequest request = parser_->release();
  const auto host_field = request[http::field::host];
  const std::string_view host(host_field.data(), host_field.size());
  if (!policy_.host_allowed(host)) {
    // A rebinding name (another site's, made to resolve here), or a name nobody configured.
    const std::string shown = printable(host, 200);
    log_.peer(peer_.substr(0, peer_.rfind(':')), LogLevel::warning,
              "web " + peer_ + ": request for host " + (host.empty() ? "(none)" : shown) + " refused");
    if (host.empty()) return refuse(http::status::bad_request, "a Host header is needed");
    const std::string why = "this server does not answer to the host " + shown +
                            " (a name it answers to can be given with --web-host)";
    return refuse(http::status::misdirected_request, why);
  }
  if (beast::websocket::is_upgrade(request)) {
    if (request.target() != "/ws") return refuse(http::status::not_found, "WebSocket endpoint is /ws");
    const auto origin = request[http::field::origin];
    if (!policy_.origin_allowed(std::string_view(origin.data(), origin.size()), host)) {
      log_.peer(peer_.substr(0, peer_.rfind(':')), LogLevel::warning,
                "web " + peer_ + ": WebSocket from origin " + printable(std::string_view(origin.data(), origin.size()), 200) +
                    " refused");
      return refuse(http::status::forbidden, "this origin may not open the WebSocket");
    }
    stream_.expires_never();
    pages_->remove(page_id_);  // from now on counted with the protocol's connections
    on_upgrade_(std::move(stream_), std::move(request));
    return;
  }
  if (request.method() != http::verb::get && request.method() != http::verb::head)
    return refuse(http::status::method_not_allowed, "GET or HEAD only");
  const auto file = files_.find(std::string_view(request.target().data(), request.target().size()));
  if (!file) return refuse(http::status::not_found, "not found");
  if (file->text) {
    http::response<http::string_body> response{http::status::ok, request.version()};
    add_page_headers(response);
    response.set(http::field::content_type, file->content_type);
    if (request.method() == http::verb::get) response.body() = *file->text;
    response.content_length(file->text->size());
    response.keep_alive(request.keep_alive());
    return reply(std::move(response));
  }
  http::file_body::value_type body;
  body.open(file->path.c_str(), beast::file_mode::scan, ec);
  if (ec) return refuse(http::status::not_found, "not found");
  const auto size = body.size();
  if (request.method() == http::verb::head) {
    http::response<http::empty_body> response{http::status::ok, request.version()};
    add_page_headers(response);
    response.set(http::field::content_type, file->content_type);
    response.content_length(size);
    response.keep_alive(request.keep_alive());
    return reply(std::move(response));
  }
  http::response<http::file_body> response{std::piecewise_construct, std::make_tuple(std::move(body)),
                                            std::make_tuple(http::status::ok, request.version())};
  add_page_headers(response);
  response.set(http::field::content_type, file->content_type);
  response.content_length(size);
  response.keep_alive(request.keep_alive());
  reply(std::move(response));
}

template <typename Response>
void HttpSession::reply(Response response) {
  auto shared = std::make_shared<Response>(std::move(response));
  const bool keep_alive = shared->keep_alive();
  stream_.expires_after(limits_.request_timeout);
  http::async_write(stream_, *shared, [self = shared_from_this(), shared, keep_alive](beast::error_code ec, std::size_t) {
    if (ec) return;
    if (keep_alive) return self->read();
    beast::error_code ignored;
    self->stream_.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ignored);
  });
}

void HttpSession::refuse(http::status status, std::string_view why) {
  http::response<http::string_body> response{status, 11};
  add_page_headers(response);
  response.set(http::field::content_type, "text/plain; charset=utf-8");
  response.body() = std::string(why) + "\n";
  response.prepare_payload();
  response.keep_alive(false);
  reply(std::move(response));
}

}  // namespace avspeech::web
