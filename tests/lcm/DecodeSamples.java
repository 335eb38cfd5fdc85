// Decodes the files lvi_encode_samples wrote (C++ lcm-gen encoding, signed) with the lcm-gen Java
// classes of the lcm-spy jar and prints the same "type.field=value" lines (doubles as IEEE-754
// bit patterns in hex). java_decode_test.sh compares the two outputs.
import java.nio.file.Files;
import java.nio.file.Paths;

public class DecodeSamples {
  static String bits(double v) { return String.format("%016x", Double.doubleToRawLongBits(v)); }

  static void arr(String name, double[] v) {
    for (int i = 0; i < v.length; ++i) System.out.println(name + "[" + i + "]=" + bits(v[i]));
  }

  public static void main(String[] args) throws Exception {
    String dir = args[0];
    lvi.joint_state_t s = new lvi.joint_state_t(Files.readAllBytes(Paths.get(dir, "state.bin")));
    lvi.joint_command_t c = new lvi.joint_command_t(Files.readAllBytes(Paths.get(dir, "command.bin")));
    lvi.control_status_t st = new lvi.control_status_t(Files.readAllBytes(Paths.get(dir, "status.bin")));
    System.out.println("state.utime=" + s.utime);
    System.out.println("state.seq=" + s.seq);
    System.out.println("state.publish_wall_utime=" + s.publish_wall_utime);
    System.out.println("state.num_joints=" + s.num_joints);
    arr("state.q", s.q);
    arr("state.qd", s.qd);
    arr("state.tau", s.tau);
    System.out.println("state.mode=" + s.mode);
    System.out.println("state.flags=" + s.flags);
    System.out.println("state.last_command_seq=" + s.last_command_seq);
    System.out.println("state.active_session_id=" + s.active_session_id);
    System.out.println("state.rejected_commands=" + s.rejected_commands);
    System.out.println("state.plant_session_id=" + s.plant_session_id);
    System.out.println("state.unauthenticated_commands=" + s.unauthenticated_commands);
    System.out.println("state.challenge=" + s.challenge);
    System.out.println("command.utime=" + c.utime);
    System.out.println("command.seq=" + c.seq);
    System.out.println("command.state_seq=" + c.state_seq);
    System.out.println("command.session_id=" + c.session_id);
    System.out.println("command.publish_wall_utime=" + c.publish_wall_utime);
    System.out.println("command.plant_session_id=" + c.plant_session_id);
    System.out.println("command.num_joints=" + c.num_joints);
    arr("command.tau", c.tau);
    System.out.println("command.flags=" + c.flags);
    System.out.println("status.utime=" + st.utime);
    System.out.println("status.command_seq=" + st.command_seq);
    System.out.println("status.state_seq=" + st.state_seq);
    System.out.println("status.session_id=" + st.session_id);
    System.out.println("status.scheme=" + st.scheme);
    System.out.println("status.solver_status=" + st.solver_status);
    System.out.println("status.iterations=" + st.iterations);
    System.out.println("status.kkt_residual=" + bits(st.kkt_residual));
    System.out.println("status.solve_us=" + bits(st.solve_us));
    System.out.println("status.tick_us=" + bits(st.tick_us));
    System.out.println("status.fallback=" + st.fallback);
    for (int i = 0; i < 3; ++i) System.out.println("status.ee_position[" + i + "]=" + bits(st.ee_position[i]));
    for (int i = 0; i < 3; ++i) System.out.println("status.ee_reference[" + i + "]=" + bits(st.ee_reference[i]));
    System.out.println("status.ee_error=" + bits(st.ee_error));
    System.out.println("status.deadline_misses=" + st.deadline_misses);
    System.out.println("status.rejected_states=" + st.rejected_states);
    System.out.println("status.unauthenticated_states=" + st.unauthenticated_states);
    System.out.println("status.num_joints=" + st.num_joints);
    arr("status.x", st.x);
    arr("status.qdd", st.qdd);
    StringBuilder mac = new StringBuilder("state.mac=");
    for (int i = 0; i < s.mac.length; ++i) mac.append(i > 0 ? "," : "").append(s.mac[i]);
    System.out.println(mac);
  }
}
