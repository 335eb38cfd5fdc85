#pragma once
// The measured state of an arm at one instant, as the robot side reports it in joint_state_t:
// the Bullet plant (plant/plant_loop.h: StateOf) and any robot bridge (examples/bridge) fill it
// from their own robot, then plant::FillState / PlantLcmAdapter::PublishState add the command
// filter's part (mode, session, seq, counters) and sign it. No Bullet, no LCM.
//
// The vectors are the caller's (referenced, not copied) and must have the arm's joint count;
// joint order is the URDF chain order, base to tip.
#include <cstdint>

#include <Eigen/Core>

namespace lvi::plant {

struct RobotState {
  int64_t utime_us;                  // robot time since the robot side started, us
  const Eigen::VectorXd& q_rad;      // joint positions, rad
  const Eigen::VectorXd& qd_rad_s;   // joint velocities, rad/s
  const Eigen::VectorXd& tau_nm;     // joint torques applied in the step that led here, N*m
  // Real time: the robot loop's periods skipped because a deadline had passed, since it started
  // (joint_state_t.late_cycles; 0 when the robot side does not count them).
  int64_t late_cycles = 0;
  // CLOCK_MONOTONIC ns when the step (or the robot's measurement) that produced this state was
  // done (joint_state_t.step_done_mono_ns; 0 = not taken): the first stamp of the loop timing.
  int64_t step_done_mono_ns = 0;
};

}  // namespace lvi::plant
