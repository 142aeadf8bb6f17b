#pragma once
// avspeechd's web listener (--web-listen): the browser display and the control page from
// the installed web directory over HTTP, and the protocol over a WebSocket at /ws, on the
// same io_context as the TCP server. It answers only the Hosts it is for (RequestPolicy).
// WebSocket clients are counted with the TCP ones (ConnectionRegistry) and meet the same
// limits; HTTP connections that only fetch pages have a small budget of their own, where a
// newcomer pushes out the idlest (PageConnections), and a deadline.
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/host_port.hpp"
#include "common/log.hpp"
#include "server/net/connection_deadlines.hpp"
#include "server/net/connection_registry.hpp"
#include "server/web/http_session.hpp"
#include "server/web/page_connections.hpp"
#include "server/web/request_policy.hpp"
#include "server/web/static_files.hpp"

namespace avspeech::web {

struct WebOptions {
  std::vector<std::filesystem::path> roots;   // the web directories (data/web, the built face), searched in order
  std::map<std::string, std::string> faces;   // name → face text (face_text.hpp), served as /face/NAME
  // name → a photo face's picture (its file's bytes, its content type), served as /face/NAME/image
  std::map<std::string, std::pair<std::string, std::string>> face_images;
  std::vector<std::string> allowed_origins;   // besides the page's own (http(s)://HOST of the request)
  std::vector<std::string> hosts;             // names the server answers to besides its addresses (--web-host)
  std::vector<std::string> trusted_proxies;   // addresses whose X-Forwarded-For / Forwarded is believed
  std::size_t max_page_connections = 64;      // HTTP connections not (yet) upgraded
  std::chrono::seconds idle_timeout{30};      // a silent WebSocket is pinged, and dropped after twice this
  HttpLimits http;
};

class WebServer {
 public:
  WebServer(boost::asio::io_context& io, ConnectionRegistry& registry, Logger& log, SessionLimits session_limits,
            WebOptions options);

  boost::asio::ip::tcp::endpoint listen(const HostPort& address);
  void stop();
  bool all_loopback() const;

 private:
  void accept(boost::asio::ip::tcp::acceptor& acceptor);
  void on_upgrade(boost::beast::tcp_stream stream, UpgradeRequest request);

  boost::asio::io_context& io_;
  ConnectionRegistry& registry_;
  Logger& log_;
  SessionLimits session_limits_;
  WebOptions options_;
  StaticFiles files_;
  RequestPolicy policy_;
  std::vector<boost::asio::ip::address> trusted_proxies_;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::acceptor>> acceptors_;
  std::shared_ptr<PageConnections> pages_;  // the HTTP sessions hold it too
  bool stopped_ = false;
};

}  // namespace avspeech::web
