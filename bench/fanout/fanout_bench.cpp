// avspeech_fanout_bench: what it costs this machine to send one message to each of N TCP
// peers on loopback, the server's fan-out of a timeline chunk, without the server: so that
// the ways of sending can be compared on their own (issue 15, "1,000 displays within
// 20 ms"). The peers live in a child process (as the displays would), each socket read
// with SO_TIMESTAMPNS, so a message's arrival is the kernel's stamp, not when the reader
// got to it. For each way of sending, `--rounds` times: every peer gets a message of
// `--bytes`, and the figure is the time from the first send to the last arrival.
//
//   one-thread     one send() per peer, in turn (what avspeechd's one network thread does)
//   two-threads    the peers split between two threads, each sending to its half
//   writev-two     one thread, each message in two pieces by writev (header + body, as a
//                  gathered write would be; one syscall per peer all the same)
//   io-uring       one thread, every send queued in an io_uring and submitted together: one
//                  system call for all peers (liburing), the kernel sending inline
//   io-uring-async the same, each send flagged IOSQE_ASYNC: the kernel's worker threads send,
//                  on any CPU, and the submission returns at once
//   two-rings      two threads, each submitting its half of the peers in its own io_uring
//
// It also says whether io_uring may be used here (io_uring_setup is probed).
//   avspeech_fanout_bench [--peers 1000] [--rounds 20] [--bytes 2000] [--json FILE]
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <liburing.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench/support/clocks.hpp"
#include "bench/support/machine.hpp"
#include "bench/support/statistics.hpp"

using namespace avspeech;

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what + ": " + std::strerror(errno)); }

struct Options {
  int peers = 1000;
  int rounds = 20;
  int bytes = 2000;
  std::string json;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--peers") o.peers = std::stoi(argv[i + 1]);
    else if (flag == "--rounds") o.rounds = std::stoi(argv[i + 1]);
    else if (flag == "--bytes") o.bytes = std::stoi(argv[i + 1]);
    else if (flag == "--json") o.json = argv[i + 1];
    else throw std::invalid_argument("unknown option " + flag);
  }
  return o;
}

// Connected pairs over loopback: the sender's ends here, the peers' ends for the child.
struct Pairs {
  std::vector<int> senders, peers;
};

Pairs connect_pairs(int n) {
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  if (bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 || listen(listener, 4096) != 0 ||
      getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length) != 0)
    fail("listen");
  Pairs p;
  for (int i = 0; i < n; ++i) {
    const int peer = socket(AF_INET, SOCK_STREAM, 0);
    if (connect(peer, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) fail("connect");
    const int sender = accept(listener, nullptr, nullptr);
    if (sender < 0) fail("accept");
    const int one = 1;
    setsockopt(sender, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    setsockopt(peer, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
    p.senders.push_back(sender);
    p.peers.push_back(peer);
  }
  close(listener);
  return p;
}

// The child: reads every peer socket; for each round, once every peer has `bytes`, writes
// the latest kernel arrival stamp (CLOCK_REALTIME ns, as SO_TIMESTAMPNS gives) to `report`.
[[noreturn]] void receive_rounds(const std::vector<int>& peers, int bytes, int rounds, int report) {
  const int epoll = epoll_create1(0);
  for (std::size_t i = 0; i < peers.size(); ++i) {
    epoll_event e{};
    e.events = EPOLLIN;
    e.data.u64 = i;
    epoll_ctl(epoll, EPOLL_CTL_ADD, peers[i], &e);
  }
  std::vector<int> got(peers.size(), 0);
  std::vector<char> buffer(65536);
  for (int round = 0; round < rounds; ++round) {
    std::size_t complete = 0;
    std::int64_t latest = 0;
    while (complete < peers.size()) {
      epoll_event events[256];
      const int n = epoll_wait(epoll, events, 256, 10000);
      if (n <= 0) _exit(2);
      for (int k = 0; k < n; ++k) {
        const std::size_t i = events[k].data.u64;
        iovec io{buffer.data(), buffer.size()};
        char control[256];
        msghdr m{};
        m.msg_iov = &io;
        m.msg_iovlen = 1;
        m.msg_control = control;
        m.msg_controllen = sizeof control;
        const ssize_t r = recvmsg(peers[i], &m, MSG_DONTWAIT);
        if (r <= 0) continue;
        for (cmsghdr* c = CMSG_FIRSTHDR(&m); c; c = CMSG_NXTHDR(&m, c))
          if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            timespec t;
            std::memcpy(&t, CMSG_DATA(c), sizeof t);
            latest = std::max<std::int64_t>(latest, t.tv_sec * 1'000'000'000LL + t.tv_nsec);
          }
        got[i] += static_cast<int>(r);
        if (got[i] >= bytes && got[i] - static_cast<int>(r) < bytes) ++complete;
      }
    }
    for (auto& g : got) g -= bytes;
    if (write(report, &latest, sizeof latest) != sizeof latest) _exit(3);
  }
  _exit(0);
}

using Sender = std::function<void(const std::vector<int>&, const std::vector<char>&)>;

void send_all(const std::vector<int>& fds, std::size_t from, std::size_t to, const std::vector<char>& message) {
  for (std::size_t i = from; i < to; ++i)
    if (send(fds[i], message.data(), message.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(message.size()))
      fail("send");
}

// Sends to fds[from, to) with one io_uring submission. `flags`: IOSQE_ASYNC hands every
// send to the kernel's io-wq worker threads instead of running it inline in the submission,
// so that the sends may run on every CPU while this thread returns.
void uring_send(const std::vector<int>& fds, std::size_t from, std::size_t to, const std::vector<char>& m,
                unsigned flags) {
  io_uring ring;
  const auto count = static_cast<unsigned>(to - from);
  if (io_uring_queue_init(count, &ring, 0) != 0) fail("io_uring_queue_init");
  for (std::size_t i = from; i < to; ++i) {
    io_uring_sqe* sqe = io_uring_get_sqe(&ring);
    io_uring_prep_send(sqe, fds[i], m.data(), m.size(), MSG_NOSIGNAL);
    sqe->flags |= flags;
  }
  if (io_uring_submit_and_wait(&ring, count) < 0) fail("io_uring_submit");
  io_uring_cqe* cqe = nullptr;
  for (unsigned done = 0; done < count; ++done) {
    if (io_uring_wait_cqe(&ring, &cqe) != 0 || cqe->res != static_cast<int>(m.size())) fail("io_uring send");
    io_uring_cqe_seen(&ring, cqe);
  }
  io_uring_queue_exit(&ring);
}

const std::vector<std::pair<std::string, Sender>>& senders() {
  static const std::vector<std::pair<std::string, Sender>> all = {
      {"one-thread", [](const std::vector<int>& fds, const std::vector<char>& m) { send_all(fds, 0, fds.size(), m); }},
      {"two-threads",
       [](const std::vector<int>& fds, const std::vector<char>& m) {
         std::thread other([&] { send_all(fds, fds.size() / 2, fds.size(), m); });
         send_all(fds, 0, fds.size() / 2, m);
         other.join();
       }},
      {"writev-two",
       [](const std::vector<int>& fds, const std::vector<char>& m) {
         for (const int fd : fds) {
           iovec pieces[2] = {{const_cast<char*>(m.data()), 4}, {const_cast<char*>(m.data()) + 4, m.size() - 4}};
           if (writev(fd, pieces, 2) != static_cast<ssize_t>(m.size())) fail("writev");
         }
       }},
      {"io-uring", [](const std::vector<int>& fds, const std::vector<char>& m) { uring_send(fds, 0, fds.size(), m, 0); }},
      {"io-uring-async",
       [](const std::vector<int>& fds, const std::vector<char>& m) { uring_send(fds, 0, fds.size(), m, IOSQE_ASYNC); }},
      {"two-rings",
       [](const std::vector<int>& fds, const std::vector<char>& m) {
         std::thread other([&] { uring_send(fds, fds.size() / 2, fds.size(), m, 0); });
         uring_send(fds, 0, fds.size() / 2, m, 0);
         other.join();
       }},
  };
  return all;
}

bool io_uring_allowed() {
#ifdef __NR_io_uring_setup
  struct {
    std::uint32_t sq_entries, cq_entries, flags, sq_thread_cpu, sq_thread_idle, features, wq_fd, resv[3];
    std::uint64_t offsets[10];
  } params{};
  const long fd = syscall(__NR_io_uring_setup, 8, &params);
  if (fd >= 0) {
    close(static_cast<int>(fd));
    return true;
  }
#endif
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    rlimit limit{};
    getrlimit(RLIMIT_NOFILE, &limit);
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_NOFILE, &limit);
    std::printf("fan-out of one %d-byte message to %d TCP peers on loopback, %d rounds per way; load %s\n", o.bytes,
                o.peers, o.rounds, bench::load_average().c_str());
    std::string json = "{\"peers\":" + std::to_string(o.peers) + ",\"bytes\":" + std::to_string(o.bytes) +
                       ",\"io_uring_allowed\":" + (io_uring_allowed() ? "true" : "false") + ",\"ways\":{";
    const std::vector<char> message(static_cast<std::size_t>(o.bytes), 'x');
    bool first = true;
    for (const auto& [name, sender] : senders()) {
      Pairs pairs = connect_pairs(o.peers);
      int report[2];
      if (pipe(report) != 0) fail("pipe");
      const pid_t child = fork();
      if (child == 0) {
        for (const int fd : pairs.senders) close(fd);
        close(report[0]);
        receive_rounds(pairs.peers, o.bytes, o.rounds, report[1]);
      }
      for (const int fd : pairs.peers) close(fd);
      close(report[1]);
      std::vector<double> spans_ms, send_ms;
      for (int round = 0; round < o.rounds; ++round) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the peers idle, as between utterances
        const std::int64_t start = bench::clock_ns(CLOCK_REALTIME);
        const std::int64_t started = bench::clock_ns(CLOCK_MONOTONIC);
        sender(pairs.senders, message);
        send_ms.push_back(static_cast<double>(bench::clock_ns(CLOCK_MONOTONIC) - started) / 1e6);
        std::int64_t last_arrival = 0;
        if (read(report[0], &last_arrival, sizeof last_arrival) != sizeof last_arrival) fail("the receivers stopped");
        spans_ms.push_back(static_cast<double>(last_arrival - start) / 1e6);
      }
      int status = 0;
      waitpid(child, &status, 0);
      for (const int fd : pairs.senders) close(fd);
      close(report[0]);
      const auto span = bench::summarize(spans_ms), sending = bench::summarize(send_ms);
      std::printf("  %-12s last arrival p50 %6.2f  p99 %6.2f ms   sending p50 %6.2f ms = %5.1f us per peer\n", name.c_str(),
                  span.p50, span.p99, sending.p50, sending.p50 * 1000 / o.peers);
      json += std::string(first ? "" : ",") + "\"" + name + "\":{\"last_arrival_ms\":" + bench::summary_json(span) +
              ",\"sending_ms\":" + bench::summary_json(sending) + "}";
      first = false;
    }
    json += "}}";
    std::printf("io_uring here: %s\n", io_uring_allowed() ? "allowed" : "not allowed (io_uring_setup refused)");
    if (!o.json.empty()) std::ofstream(o.json) << json << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_fanout_bench: " << e.what() << "\n";
    return 1;
  }
}
