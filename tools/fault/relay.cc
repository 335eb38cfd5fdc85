// lvi_fault relay --pair FROM:TO [--pair ...] --drop P [--seed S] [--duration S]
//   Forwards every message of channel FROM to channel TO unchanged, except that each one is
//   dropped with probability P (seeded, reproducible for the same message order). Runs until
//   SIGINT/SIGTERM or --duration; prints {"relay": {FROM: {received, forwarded, dropped}}}.
#include <cstdio>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct RelayPair {
  std::string from, to;
  int64_t received = 0, forwarded = 0, dropped = 0, unverified = 0;
};

struct RelayOptions {
  std::vector<std::string> pairs;
  double drop = 0.0, duration = 0.0;
  uint64_t seed = 1;
};

std::vector<RelayPair> ParsePairs(const std::vector<std::string>& pairs) {
  std::vector<RelayPair> relays;
  for (const std::string& p : pairs) {
    const auto colon = p.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == p.size()) {
      throw std::runtime_error("--pair: expected FROM:TO, got \"" + p + "\"");
    }
    relays.push_back({p.substr(0, colon), p.substr(colon + 1)});
    if (relays.back().from == relays.back().to) {
      throw std::runtime_error("--pair: FROM and TO must differ, got \"" + p + "\"");
    }
  }
  return relays;
}

struct Ctx {
  lcm::LCM* lcm;
  RelayPair* pair;
  std::mt19937_64* rng;
  std::uniform_real_distribution<double>* u;
  double drop;
};

void Forward(const lcm::ReceiveBuffer* rbuf, const std::string&, Ctx* c) {
  ++c->pair->received;
  if ((*c->u)(*c->rng) < c->drop) {
    ++c->pair->dropped;
    return;
  }
  // The MAC binds the channel: with the key, a verified message is re-signed for the channel it
  // goes out on (a trusted relay); anything else is forwarded unchanged.
  const int len = static_cast<int>(rbuf->data_size);
  const wire::Authenticator& auth = Auth();
  if (auth.secure() && auth.Verify(c->pair->from, rbuf->data, len) == wire::AuthCheck::kOk) {
    std::vector<uint8_t> b(static_cast<const uint8_t*>(rbuf->data),
                           static_cast<const uint8_t*>(rbuf->data) + len);
    auth.Sign(c->pair->to, b.data(), len);
    c->lcm->publish(c->pair->to, b.data(), static_cast<unsigned>(len));
  } else {
    if (auth.secure()) ++c->pair->unverified;
    c->lcm->publish(c->pair->to, rbuf->data, rbuf->data_size);
  }
  ++c->pair->forwarded;
}

int RunRelay(const CommonOptions& c, const RelayOptions& o) {
  std::optional<lcm::LCM> slot;
  lcm::LCM& lcm = OpenLcm(slot, c.url);
  std::vector<RelayPair> relays = ParsePairs(o.pairs);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Ctx> ctx(relays.size());
  for (std::size_t i = 0; i < relays.size(); ++i) {
    ctx[i] = Ctx{&lcm, &relays[i], &rng, &u, o.drop};
    // Exact channel match: escape nothing (channel names here are plain identifiers).
    lcm.subscribeFunction(relays[i].from, &Forward, &ctx[i])->setQueueCapacity(100000);
  }
  std::fprintf(stderr, "lvi_fault relay: forwarding, drop probability %g, seed %llu\n", o.drop,
               static_cast<unsigned long long>(o.seed));
  const double end = o.duration > 0 ? NowS() + o.duration : std::numeric_limits<double>::infinity();
  while (!Stopped() && NowS() < end) lcm.handleTimeout(50);
  nlohmann::json out;
  for (const RelayPair& r : relays) {
    out["relay"][r.from] = {{"to", r.to}, {"received", r.received}, {"forwarded", r.forwarded},
                            {"dropped", r.dropped}, {"unverified", r.unverified}};
  }
  out["drop_probability"] = o.drop;
  std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace

Subcommand AddRelay(CLI::App& app, CommonOptions& c) {
  auto o = std::make_shared<RelayOptions>();
  CLI::App* s = app.add_subcommand("relay", "forward channels, dropping a share of the messages");
  AddCommonOptions(s, c, true);
  s->add_option("--pair", o->pairs, "FROM:TO channel pair (repeatable)")->required();
  s->add_option("--drop", o->drop, "drop probability in [0, 1]")->check(CLI::Range(0.0, 1.0));
  s->add_option("--seed", o->seed, "random seed")->capture_default_str();
  s->add_option("--duration", o->duration, "stop after S s (0 = until a signal)")
      ->check(CLI::NonNegativeNumber);
  return {s, [&c, o] { return RunRelay(c, *o); }};
}

}  // namespace lvi::tools::fault
