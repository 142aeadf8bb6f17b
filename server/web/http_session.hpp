#pragma once
// One browser's HTTP connection to avspeechd's web listener (Boost.Beast): it answers only
// requests for a Host the server answers to (RequestPolicy: DNS rebinding), serves the
// display and control pages from StaticFiles, and hands a WebSocket upgrade request on /ws
// from an allowed origin, with its socket, to the server, which starts the protocol. It
// holds a place in the page connections' budget (PageConnections) until it ends or upgrades.
#include <chrono>
#include <functional>
#include <memory>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "common/log.hpp"
#include "server/web/page_connections.hpp"
#include "server/web/request_policy.hpp"
#include "server/web/static_files.hpp"

namespace avspeech::web {

using UpgradeRequest = boost::beast::http::request<boost::beast::http::empty_body>;
// Called with the connection and the request that asks to upgrade it.
using UpgradeHandler = std::function<void(boost::beast::tcp_stream, UpgradeRequest)>;

struct HttpLimits {
  std::size_t max_header_bytes = 8 << 10;
  std::chrono::seconds request_timeout{15};  // to send a whole request, and between requests
};

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(boost::asio::ip::tcp::socket socket, const StaticFiles& files, const RequestPolicy& policy,
              std::shared_ptr<PageConnections> pages, UpgradeHandler on_upgrade, HttpLimits limits, Logger& log);
  ~HttpSession();
  // Takes its place among the page connections (closing the idlest if need be), then reads.
  void start();
  void close();  // at once (pushed out by a newcomer)

 private:
  void read();
  void on_request(boost::beast::error_code ec);
  template <typename Response>
  void reply(Response response);
  void refuse(boost::beast::http::status status, std::string_view why);

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::empty_body>> parser_;
  const StaticFiles& files_;
  const RequestPolicy& policy_;
  std::shared_ptr<PageConnections> pages_;  // shared: a session may outlive the server in the io_context
  std::uint64_t page_id_ = 0;
  UpgradeHandler on_upgrade_;
  HttpLimits limits_;
  Logger& log_;
  std::string peer_;
};

// The headers every page response carries: no caching (an upgraded kiosk serves new files at
// once), and cross-origin isolation (COOP + COEP), without which a browser coarsens
// performance.now() to 100 µs and the page's clock estimate with it.
void add_page_headers(boost::beast::http::fields& fields);

}  // namespace avspeech::web
