#include "client/speechd/pipe_lines.hpp"

#include <istream>

#include <unistd.h>

namespace avspeech::speechd {

namespace asio = boost::asio;

PipeLines::PipeLines(asio::io_context& io, int input_fd, int output_fd, std::size_t max_line_bytes)
    : input_(io, ::dup(input_fd)), output_(io, ::dup(output_fd)), buffer_(max_line_bytes) {}

void PipeLines::read(std::function<void(std::string_view)> on_line, std::function<void(const std::string&)> closed) {
  on_line_ = std::move(on_line);
  closed_ = std::move(closed);
  read_more();
}

void PipeLines::read_more() {
  asio::async_read_until(input_, buffer_, '\n', [this](boost::system::error_code ec, std::size_t length) {
    if (ec) {
      if (closed_)
        closed_(ec == asio::error::not_found ? "a line over the length limit" : ec == asio::error::eof ? "end of input" : ec.message());
      return;
    }
    std::string line(asio::buffers_begin(buffer_.data()), asio::buffers_begin(buffer_.data()) + static_cast<long>(length));
    buffer_.consume(length);
    line.pop_back();  // the LF
    on_line_(line);
    read_more();
  });
}

void PipeLines::write(std::string_view text) {
  if (output_lost_) return;
  queue_.emplace_back(text);
  if (!writing_) write_next();
}

void PipeLines::when_written(std::function<void()> done) {
  if (!writing_ || output_lost_) return done();
  drained_ = std::move(done);
}

void PipeLines::write_next() {
  if (queue_.empty()) {
    writing_ = false;
    if (drained_) std::exchange(drained_, nullptr)();
    return;
  }
  writing_ = true;
  asio::async_write(output_, asio::buffer(queue_.front()), [this](boost::system::error_code ec, std::size_t) {
    queue_.pop_front();
    if (ec) {
      output_lost_ = true;
      queue_.clear();
    }
    write_next();
  });
}

}  // namespace avspeech::speechd
