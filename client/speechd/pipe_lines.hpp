#pragma once
// Lines in from one pipe and text out to another, on an io_context, without blocking it:
// the module's standard input and output, which speech-dispatcher holds the other ends of.
#include <deque>
#include <functional>
#include <string>
#include <string_view>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>

namespace avspeech::speechd {

class PipeLines {
 public:
  // Reads from and writes to duplicates of the two descriptors. A line longer than
  // `max_line_bytes` ends the input, as its end would.
  PipeLines(boost::asio::io_context& io, int input_fd, int output_fd, std::size_t max_line_bytes);

  // Each line without its LF (a CR before it kept); `closed` with the reason once the input
  // ends.
  void read(std::function<void(std::string_view)> on_line, std::function<void(const std::string&)> closed);
  // Queued and written in order.
  void write(std::string_view text);
  // `done` once everything queued has been written (or the output is gone).
  void when_written(std::function<void()> done);

 private:
  void read_more();
  void write_next();

  boost::asio::posix::stream_descriptor input_, output_;
  boost::asio::streambuf buffer_;
  std::function<void(std::string_view)> on_line_;
  std::function<void(const std::string&)> closed_;
  std::deque<std::string> queue_;
  bool writing_ = false;
  bool output_lost_ = false;
  std::function<void()> drained_;
};

}  // namespace avspeech::speechd
