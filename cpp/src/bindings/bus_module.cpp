// tturt._bus: the live LCM bus for Python (tturt sil, tturt.daemons.LcmBus, the tests'
// harness), through LCM's C++ API. Apart from tturt._node, which has no sockets.
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace {

// A live LCM listener for Python through LCM's C++ API: lcm 1.5.3 hands a datagram that
// ends inside its channel name (no terminating NUL) to its handlers with a negative
// payload size, and its Python binding segfaults copying it (two datagrams take down any
// Python subscriber). Here such a message is refused before it is copied; the rest are
// queued in C++ and handed to Python as (channel, bytes).
class Listener {
 public:
  explicit Listener(const std::string& url) : lc_(url) {
    if (!lc_.good()) throw std::runtime_error("cannot open LCM at '" + url + "'");
  }
  void Subscribe(const std::string& channel) {
    if (subscribed_.count(channel)) return;
    lc_.subscribeFunction(channel, &Listener::OnMessage, this)->setQueueCapacity(100000);
    subscribed_.insert(channel);
  }
  /// Waits up to timeout_ms for messages (GIL released), takes every one queued, returns them.
  py::list Poll(int timeout_ms) {
    {
      py::gil_scoped_release release;
      if (lc_.handleTimeout(std::max(0, timeout_ms)) > 0)
        for (int i = 0; i < 100000 && lc_.handleTimeout(0) > 0; ++i) {
        }
    }
    py::list out;
    for (auto& [channel, data] : queue_) out.append(py::make_tuple(channel, py::bytes(data)));
    queue_.clear();
    return out;
  }
  void Publish(const std::string& channel, const py::bytes& data) {
    const std::string s = data;
    lc_.publish(channel, s.data(), static_cast<unsigned int>(s.size()));
  }
  int Fileno() { return lc_.getFileno(); }

 private:
  static void OnMessage(const lcm::ReceiveBuffer* buffer, const std::string& channel, Listener* self) {
    // A datagram that ends inside its channel name leaves LCM with a negative payload
    // size, seen here as about 4 GB: copying it is what crashes Python's lcm. Counted, dropped.
    if (buffer->data_size > kMaxMessageBytes) {
      ++self->refused_;
      return;
    }
    self->queue_.emplace_back(channel, std::string(static_cast<const char*>(buffer->data), buffer->data_size));
  }
  static constexpr std::uint32_t kMaxMessageBytes = 1u << 24;  // 16 MiB: far above any tturt message

 public:
  std::int64_t refused() const { return refused_; }

 private:
  std::int64_t refused_ = 0;
  lcm::LCM lc_;
  std::set<std::string> subscribed_;
  std::vector<std::pair<std::string, std::string>> queue_;
};

}  // namespace

PYBIND11_MODULE(_bus, m) {
  m.doc() = "The live LCM bus: a listener that refuses the datagrams that crash Python's lcm";
  py::class_<Listener>(m, "Listener", "A live LCM listener through LCM's C++ API (Python's lcm crashes on some datagrams).")
      .def(py::init<const std::string&>(), py::arg("url"))
      .def("subscribe", &Listener::Subscribe, py::arg("channel"), "Receive this channel (exact name).")
      .def("poll", &Listener::Poll, py::arg("timeout_ms"),
           "Waits up to timeout_ms, then returns every message received: [(channel, bytes)].")
      .def("publish", &Listener::Publish, py::arg("channel"), py::arg("data"), "Sends raw bytes on a channel.")
      .def("fileno", &Listener::Fileno, "LCM's file descriptor, readable when a message is waiting (for select).")
      .def_property_readonly("refused", &Listener::refused, "malformed messages dropped (an impossible size)");
}
