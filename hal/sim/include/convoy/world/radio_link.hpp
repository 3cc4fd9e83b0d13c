#pragma once
// The simulated radio link between neighbouring trucks of the lock-step simulator: each
// truck's message reaches trucks i-1 and i+1 after a latency, at most at the link's rate,
// and each copy is lost with a probability: independently (`drop`), or in bursts (a
// Gilbert-Elliott two-state chain per channel), and never during an outage. Generic in
// the message, so the world knows nothing of what trucks say. Not real-time (queues grow).
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

namespace convoy::world {

// Gilbert-Elliott loss: every channel (one direction between two neighbours) is in a good
// or a bad state. At each copy it sends, the channel first moves (good -> bad with
// p_good_bad, bad -> good with p_bad_good), then loses the copy with the state's
// probability: LinkParams::drop when good, drop_bad when bad. Long-run loss rate
//   pi_bad * drop_bad + (1 - pi_bad) * drop,  pi_bad = p_good_bad / (p_good_bad + p_bad_good),
// and a bad spell lasts 1 / p_bad_good copies on average.
struct BurstLoss {
  bool enabled = false;
  double p_good_bad = 0.0;
  double p_bad_good = 1.0;
  double drop_bad = 1.0;
  [[nodiscard]] double stationary_bad() const {
    return p_good_bad + p_bad_good > 0.0 ? p_good_bad / (p_good_bad + p_bad_good) : 0.0;
  }
};

// No copy gets through while it would be in the air during [from_s, to_s): sent before
// to_s and arriving at or after from_s. truck 0: every channel; truck k (1-based): the
// channels to and from truck k (its radio is out).
struct Outage {
  int truck = 0;
  double from_s = 0.0;
  double to_s = 0.0;
};

struct LinkParams {
  double rate_hz = 50.0;    // each truck's publish rate
  double latency_s = 0.01;  // one-way delay [s]
  double drop = 0.0;        // probability that one copy is lost (in the good state with a burst model)
  BurstLoss burst{};
  std::vector<Outage> outages{};
};

// How many copies were sent, and lost to each cause, over the whole link.
struct LinkCounters {
  std::uint64_t sent = 0;     // copies handed to a channel (two per publish for an inner truck)
  std::uint64_t dropped = 0;  // lost to drop or the burst model
  std::uint64_t outage = 0;   // lost to an outage (and not already dropped)
};

template <class Msg>
class RadioLink {
 public:
  struct Delivered {
    Msg msg;
    double arrived = 0.0;  // world time it reached the receiver [s]
  };

  RadioLink(const LinkParams& p, int trucks)
      : p_(p), next_publish_(static_cast<std::size_t>(trucks), 0.0), up_(static_cast<std::size_t>(trucks)),
        down_(static_cast<std::size_t>(trucks)) {}

  // Sends truck `sender`'s message at world time `now`; losses are drawn from `rng`. The
  // draws per copy are fixed (the burst transition if enabled, then the loss), whether or
  // not an outage blocks the copy, so an outage does not shift the rest of a run's
  // random stream.
  void publish(int sender, const Msg& m, double now, std::mt19937_64& rng) {
    const auto i = static_cast<std::size_t>(sender);
    if (sender < 0 || i >= next_publish_.size() || now + 1e-9 < next_publish_[i]) return;
    next_publish_[i] = now + 1.0 / p_.rate_hz;
    const double arrives = now + p_.latency_s;
    for (int to : {sender - 1, sender + 1}) {
      Channel* ch = channel(sender, to);
      if (!ch) continue;
      ++counters_.sent;
      double drop = p_.drop;
      if (p_.burst.enabled) {
        const double u = uniform_(rng);
        ch->bad = ch->bad ? !(u < p_.burst.p_bad_good) : u < p_.burst.p_good_bad;
        if (ch->bad) drop = p_.burst.drop_bad;
      }
      if (uniform_(rng) < drop) {
        ++counters_.dropped;
        continue;
      }
      if (blocked(sender, to, now, arrives)) {
        ++counters_.outage;
        continue;
      }
      ch->in_flight.push_back({m, arrives});
    }
  }

  // Hands over every message that has arrived by `now`; the newest one per channel wins.
  void deliver(double now) {
    for (auto* side : {&up_, &down_}) {
      for (Channel& ch : *side) {
        while (!ch.in_flight.empty() && ch.in_flight.front().arrived <= now + 1e-12) {
          ch.delivered = ch.in_flight.front();
          ch.in_flight.pop_front();
        }
      }
    }
  }

  // The newest message from `sender` that has reached `receiver`, if any.
  [[nodiscard]] const std::optional<Delivered>& latest(int receiver, int sender) const {
    const Channel* ch = const_cast<RadioLink*>(this)->channel(sender, receiver);
    return ch ? ch->delivered : none_;
  }

  [[nodiscard]] const LinkCounters& counters() const { return counters_; }

 private:
  struct Channel {  // one direction between two neighbours
    std::deque<Delivered> in_flight;
    std::optional<Delivered> delivered;
    bool bad = false;  // Gilbert-Elliott state; every channel starts good
  };
  Channel* channel(int from, int to) {
    const auto n = static_cast<int>(up_.size());
    if (to == from - 1 && from > 0 && from < n) return &up_[static_cast<std::size_t>(from)];
    if (to == from + 1 && from >= 0 && to < n) return &down_[static_cast<std::size_t>(from)];
    return nullptr;
  }
  // Trucks are 0-based here, 1-based in Outage::truck.
  [[nodiscard]] bool blocked(int from, int to, double sent, double arrives) const {
    for (const Outage& o : p_.outages) {
      const bool mine = o.truck == 0 || o.truck == from + 1 || o.truck == to + 1;
      if (mine && sent < o.to_s && arrives >= o.from_s) return true;
    }
    return false;
  }

  LinkParams p_;
  std::vector<double> next_publish_;
  std::vector<Channel> up_, down_;  // up_[i]: i -> i-1, down_[i]: i -> i+1
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::optional<Delivered> none_;
  LinkCounters counters_;
};

}  // namespace convoy::world
