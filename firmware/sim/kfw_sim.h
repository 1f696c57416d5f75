/*
 * kfw_sim.h - the SIMULATOR's side of the C binding, not firmware: never built for the robot.
 *
 * Two things the simulator needs around the firmware, in double precision:
 *   - the DC-motor plant model of firmware/motor.py (MotorModel.wheel_force): duty ratio and motor
 *     speed to the wheel's contact force, as the real motors, gears and carpet would produce it;
 *   - batched entry points that convert the simulator's double arrays to the firmware's floats
 *     at the boundary and step every robot in one call (optionally fused with the plant model).
 */
#ifndef KFW_SIM_H
#define KFW_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "kickoff_fw.h"

/* One wheel's drive, the fields of firmware.motor.MotorModel (SI units). */
typedef struct {
    double battery_voltage_v;
    double resistance_ohm;
    double inductance_h;
    double torque_constant_nm_per_a;
    double back_emf_constant_v_s;
    double no_load_current_a;
    double pwm_period_s;
    int diode;                 /* 1: "diode" freewheeling, 0: "synchronous" */
    double reduction_ratio;
    double gear_efficiency;
    double wheel_radius_m;
    double traction_force_n;
} kfw_plant_motor;

/* MotorModel.current: average motor current (A) at duty ratio `duty` and shaft speed `omega`. */
double kfw_plant_current(const kfw_plant_motor *motor, double duty, double omega);

/* MotorModel.wheel_force: contact force (N) along the wheel's rolling direction. */
double kfw_plant_wheel_force(const kfw_plant_motor *motor, double duty, double omega);

/* kfw_fleet_step() on double arrays: motor_omega (count x 4), gyro (count), duty out (count x 4). */
void kfw_sim_fleet_step(const kfw_law *law, kfw_robot *robots, size_t count,
                        const double *motor_omega, const double *gyro_radps, uint32_t tick,
                        double *duty);

/* The fleet step fused with the plant: writes the wheel forces (count x 4, N) the duty ratios
 * produce at the given motor speeds, i.e. wheel_force(step(...), motor_omega). */
void kfw_sim_fleet_step_forces(const kfw_law *law, kfw_robot *robots, size_t count,
                               const kfw_plant_motor *motor, const double *motor_omega,
                               const double *gyro_radps, uint32_t tick, double *force);

/* The rigid bodies' side of one 2 ms step (sim/physics.py: wheel_speeds, step), in double. */
typedef struct {
    double wheel_matrix[4][3];  /* rows (d_x, d_y, moment arm) of Eq. 2, body frame, m */
    double wheel_radius_m;
    double reduction_ratio;     /* motor turns per wheel turn */
    double traction_limit_n;    /* |wheel force| <= mu m g / 4 */
} kfw_sim_body;

/* The whole robot loop of one step for every robot, from the rigid bodies' state to the forces
 * on them: sense (each wheel's no-slip speed from the body velocity, Eq. 1 / r, and the gyro),
 * control (kfw_control_step), motors (kfw_plant_wheel_force), traction clip, wheel forces to the
 * body (F = A^T f, Eq. 3) and body frame to world frame.
 *   records: count rows of pymunk.batch's (angle, x, y, vx, vy, omega), world frame;
 *   forces:  count rows of (fx, fy, torque), world frame, written. */
void kfw_sim_fleet_step_bodies(const kfw_law *law, kfw_robot *robots, size_t count,
                               const kfw_plant_motor *motor, const kfw_sim_body *body,
                               const double *records, uint32_t tick, double *forces);

/* The kicker task (kfw_kicker_step) of `count` robots, after their control step: sensed[n] is
 * robot n's ball sensor (nonzero: the ball touches the kicker), speed[n] gets the ball speed of
 * its kick in m/s, or 0 when it did not fire. */
void kfw_sim_fleet_kick(const kfw_law *law, kfw_robot *robots, size_t count,
                        const uint8_t *sensed, double *speed);

#endif
