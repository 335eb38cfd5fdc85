// Writes the seed corpus of the message fuzz targets: valid encoded lvi messages (and short
// sequences of them in the fuzz_common.h Split format) to corpus/<target>/. Run once; the
// output is committed. Usage: lvi_fuzz_make_corpus CORPUS_DIR
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"

namespace {
template <class M>
std::vector<uint8_t> Enc(const M& m) {
  std::vector<uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
// One input of k equal-sized messages; tag's low 2 bits = k - 1.
std::vector<uint8_t> Seq(uint8_t tag, const std::vector<std::vector<uint8_t>>& msgs) {
  std::vector<uint8_t> out{static_cast<uint8_t>((tag & ~3u) | ((msgs.size() - 1) & 3u))};
  for (const auto& m : msgs) out.insert(out.end(), m.begin(), m.end());
  return out;
}
void Write(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
lvi::joint_command_t Cmd(int64_t seq, int64_t session) {
  lvi::joint_command_t c{};
  c.utime = seq * 1000; c.seq = seq; c.state_seq = seq; c.session_id = session;
  c.publish_wall_utime = 1700000000000000 + seq; c.num_joints = 6;
  c.tau = {0.0, 30.5, -10.25, 0.5, 0.1, -0.05};
  return c;
}
lvi::joint_state_t State(int64_t seq) {
  lvi::joint_state_t s{};
  s.utime = seq * 1000; s.seq = seq; s.publish_wall_utime = 1700000000000000 + seq; s.num_joints = 6;
  s.q = {0.0, 0.7853981633974483, -2.6179938779914944, 0.0, 0.0, 0.0};
  s.qd = {0.0, 0.01, -0.02, 0.0, 0.0, 0.0};
  s.tau = {0.0, 30.5, -10.25, 0.5, 0.1, -0.05};
  s.mode = 1; s.flags = 0; s.last_command_seq = seq - 1; s.active_session_id = 99; s.rejected_commands = 0;
  s.plant_session_id = 5;
  return s;
}
lvi::control_status_t Status(int64_t seq) {
  lvi::control_status_t s{};
  s.utime = seq * 1000; s.command_seq = seq; s.state_seq = seq; s.session_id = 99;
  s.scheme = "mtn"; s.solver_status = "solved"; s.iterations = 12; s.kkt_residual = 1e-9;
  s.solve_us = 20; s.tick_us = 40; s.fallback = 0;
  for (int i = 0; i < 3; ++i) { s.ee_position[i] = 0.5; s.ee_reference[i] = 0.5; }
  s.ee_error = 1e-6; s.deadline_misses = 0; s.rejected_states = 0; s.num_joints = 6;
  s.x.assign(6, 0.1); s.qdd.assign(6, 0.2);
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: lvi_fuzz_make_corpus CORPUS_DIR\n");
    return 2;
  }
  const std::string d = argv[1];
  // plant_command: single, in order, duplicate, takeover by another session
  Write(d + "/plant_command/one", Seq(0, {Enc(Cmd(0, 99))}));
  Write(d + "/plant_command/in_order", Seq(0, {Enc(Cmd(0, 99)), Enc(Cmd(1, 99)), Enc(Cmd(2, 99))}));
  Write(d + "/plant_command/duplicate", Seq(0, {Enc(Cmd(5, 99)), Enc(Cmd(5, 99))}));
  Write(d + "/plant_command/two_sessions", Seq(0, {Enc(Cmd(0, 99)), Enc(Cmd(0, 7))}));
  // controller_state
  Write(d + "/controller_state/one", Seq(0, {Enc(State(0))}));
  Write(d + "/controller_state/in_order", Seq(0, {Enc(State(0)), Enc(State(1)), Enc(State(2))}));
  lvi::joint_state_t rep = State(1);
  rep.flags = 8;
  Write(d + "/controller_state/republished", Seq(0, {Enc(State(1)), Enc(rep)}));
  Write(d + "/controller_state/backwards", Seq(0, {Enc(State(3)), Enc(State(2))}));
  // logger: tag bits 2-7 choose channels (0 state, 1 command, 2 status) per message
  auto pad = [](std::vector<uint8_t> a, std::size_t n) { a.resize(n, 0); return a; };
  const std::vector<uint8_t> st = Enc(State(0)), cm = Enc(Cmd(0, 99)), ss = Enc(Status(0));
  Write(d + "/logger/state", Seq(0 << 2, {st}));
  Write(d + "/logger/command", Seq(1 << 2, {cm}));
  Write(d + "/logger/status", Seq(2 << 2, {ss}));
  // A tick: state, command, status (equal parts; shorter ones padded, so they are rejected
  // by size: still a good seed for the decoders).
  const std::size_t n = ss.size() > st.size() ? ss.size() : st.size();
  Write(d + "/logger/tick", Seq(static_cast<uint8_t>((0 << 2) | (1 << 4) | (2 << 6)),
                                {pad(st, n), pad(cm, n), pad(ss, n)}));
  std::printf("corpus written to %s\n", d.c_str());
  return 0;
}
