// Writes one encoded, signed message of each lvi type to DIR/{state,command,status}.bin and
// prints, one "type.field=value" per line, the values it put in (doubles as their IEEE-754 bit patterns in hex). Used by
// java_decode_test.sh: the lcm-gen Java classes (the lcm-spy jar) must decode these C++ bytes to
// exactly the same values. Usage: lvi_encode_samples DIR
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"

namespace {

template <class Msg>
bool Write(const std::string& path, const lvi::wire::Authenticator& auth, const std::string& ch,
           const Msg& m) {
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(ch, m, buf);
  if (len < 0) return false;
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(buf.data()), len);
  return static_cast<bool>(f);
}

// A double as its IEEE-754 bit pattern (exact, the same text in C++ and Java).
unsigned long long Bits(double v) {
  unsigned long long u = 0;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

void Arr(const char* name, const std::vector<double>& v) {
  for (size_t i = 0; i < v.size(); ++i) std::printf("%s[%zu]=%016llx\n", name, i, Bits(v[i]));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: lvi_encode_samples DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  lvi::wire::Key key{};
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(3 * i + 7);
  const lvi::wire::Authenticator auth(key);

  lvi::joint_state_t s{};
  s.utime = 1234567;
  s.seq = -42;
  s.publish_wall_utime = 1700000000123456;
  s.num_joints = 3;
  s.q = {0.1, -2.5, 3.141592653589793};
  s.qd = {1e-300, -0.0, 7.25};
  s.tau = {-100.5, 0.0, 1e10};
  s.mode = lvi::joint_state_t::MODE_SAFE;
  s.flags = lvi::joint_state_t::FLAG_TORQUE_SATURATED | lvi::joint_state_t::FLAG_STANDSTILL;
  s.last_command_seq = 9000000000;
  s.active_session_id = 0x7fffffffffffffff;
  s.rejected_commands = 5;
  s.plant_session_id = 123456789012345;
  s.unauthenticated_commands = 77;
  s.challenge = -0x123456789abcdef;
  lvi::joint_command_t c{};
  c.utime = 999;
  c.seq = 1;
  c.state_seq = 2;
  c.session_id = 314159;
  c.publish_wall_utime = 42;
  c.plant_session_id = 271828;
  c.num_joints = 2;
  c.tau = {-3.5, 123.25};
  c.flags = lvi::joint_command_t::FLAG_HELLO;
  lvi::control_status_t st{};
  st.utime = 5;
  st.command_seq = 6;
  st.state_seq = 7;
  st.session_id = 8;
  st.scheme = "mvn";
  st.solver_status = "task_relaxed";
  st.iterations = 17;
  st.kkt_residual = 1.5e-12;
  st.solve_us = 0.75;
  st.tick_us = 12.5;
  st.fallback = 1;
  for (int i = 0; i < 3; ++i) {
    st.ee_position[i] = 0.1 * (i + 1);
    st.ee_reference[i] = -0.2 * (i + 1);
  }
  st.ee_error = 3.3e-6;
  st.deadline_misses = 11;
  st.rejected_states = 12;
  st.unauthenticated_states = 13;
  st.num_joints = 2;
  st.x = {0.5, -0.5};
  st.qdd = {2.0, -4.0};
  if (!Write(dir + "/state.bin", auth, lvi::kStateChannel, s) ||
      !Write(dir + "/command.bin", auth, lvi::kCommandChannel, c) ||
      !Write(dir + "/status.bin", auth, lvi::kStatusChannel, st)) {
    std::fprintf(stderr, "lvi_encode_samples: cannot write into %s\n", dir.c_str());
    return 2;
  }
  // What the Java side must print (same order, same format).
  std::printf("state.utime=%lld\nstate.seq=%lld\nstate.publish_wall_utime=%lld\nstate.num_joints=%d\n",
              static_cast<long long>(s.utime), static_cast<long long>(s.seq),
              static_cast<long long>(s.publish_wall_utime), s.num_joints);
  Arr("state.q", s.q);
  Arr("state.qd", s.qd);
  Arr("state.tau", s.tau);
  std::printf("state.mode=%d\nstate.flags=%d\nstate.last_command_seq=%lld\nstate.active_session_id=%lld\n"
              "state.rejected_commands=%lld\nstate.plant_session_id=%lld\nstate.unauthenticated_commands=%lld\n"
              "state.challenge=%lld\n",
              s.mode, s.flags, static_cast<long long>(s.last_command_seq),
              static_cast<long long>(s.active_session_id), static_cast<long long>(s.rejected_commands),
              static_cast<long long>(s.plant_session_id), static_cast<long long>(s.unauthenticated_commands),
              static_cast<long long>(s.challenge));
  std::printf("command.utime=%lld\ncommand.seq=%lld\ncommand.state_seq=%lld\ncommand.session_id=%lld\n"
              "command.publish_wall_utime=%lld\ncommand.plant_session_id=%lld\ncommand.num_joints=%d\n",
              static_cast<long long>(c.utime), static_cast<long long>(c.seq),
              static_cast<long long>(c.state_seq), static_cast<long long>(c.session_id),
              static_cast<long long>(c.publish_wall_utime), static_cast<long long>(c.plant_session_id),
              c.num_joints);
  Arr("command.tau", c.tau);
  std::printf("command.flags=%d\n", c.flags);
  std::printf("status.utime=%lld\nstatus.command_seq=%lld\nstatus.state_seq=%lld\nstatus.session_id=%lld\n"
              "status.scheme=%s\nstatus.solver_status=%s\nstatus.iterations=%d\nstatus.kkt_residual=%016llx\n"
              "status.solve_us=%016llx\nstatus.tick_us=%016llx\nstatus.fallback=%d\n",
              static_cast<long long>(st.utime), static_cast<long long>(st.command_seq),
              static_cast<long long>(st.state_seq), static_cast<long long>(st.session_id),
              st.scheme.c_str(), st.solver_status.c_str(), st.iterations, Bits(st.kkt_residual),
              Bits(st.solve_us), Bits(st.tick_us), st.fallback);
  for (int i = 0; i < 3; ++i) std::printf("status.ee_position[%d]=%016llx\n", i, Bits(st.ee_position[i]));
  for (int i = 0; i < 3; ++i) std::printf("status.ee_reference[%d]=%016llx\n", i, Bits(st.ee_reference[i]));
  std::printf("status.ee_error=%016llx\nstatus.deadline_misses=%lld\nstatus.rejected_states=%lld\n"
              "status.unauthenticated_states=%lld\nstatus.num_joints=%d\n",
              Bits(st.ee_error), static_cast<long long>(st.deadline_misses),
              static_cast<long long>(st.rejected_states), static_cast<long long>(st.unauthenticated_states),
              st.num_joints);
  Arr("status.x", st.x);
  Arr("status.qdd", st.qdd);
  // The MAC too: the Java class must carry the 32 bytes the C++ side signed.
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(lvi::kStateChannel, s, buf);
  std::printf("state.mac=");
  for (int i = len - 32; i < len; ++i) {
    std::printf("%d%s", static_cast<int8_t>(buf[static_cast<size_t>(i)]), i + 1 < len ? "," : "\n");
  }
  return 0;
}
