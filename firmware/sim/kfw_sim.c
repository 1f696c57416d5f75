/*
 * kfw_sim.c - the SIMULATOR's plant model and batched entry points (kfw_sim.h). Not firmware:
 * this file models the motors the firmware drives, line by line after firmware/motor.py.
 */
#include <math.h>

#include "kfw_sim.h"

/* Below this motor speed (rad/s) Coulomb friction fades linearly to zero (firmware/motor.py
 * _FRICTION_SPEED_EPS_RADPS). */
#define FRICTION_SPEED_EPS_RADPS 0.5

static double clip(double value, double low, double high)
{
    return value < low ? low : (value > high ? high : value);
}

static double current_diode(const kfw_plant_motor *m, double p, double w)
{
    /* Solve for the drive direction and mirror back: g(-p, -w) = -g(p, w). */
    double volts = m->battery_voltage_v, ohms = m->resistance_ohm;
    double tau = m->inductance_h / ohms, period = m->pwm_period_s;
    double sign = p < 0.0 ? -1.0 : 1.0;
    double mag = fabs(p);
    double emf = sign * m->back_emf_constant_v_s * w;
    double conducting = 1.0, amps;
    if (emf > 0.0) {
        /* Current at the end of the on phase, starting from zero; the shorted winding then decays
         * towards -emf/R and stops at zero after t_zero. */
        double peak = (volts - emf) / ohms * -expm1(-mag * period / tau);
        double t_zero = tau * log1p(peak * ohms / emf);
        conducting = fmin(1.0, mag + t_zero / period);
        if (!isfinite(conducting)) {
            conducting = 1.0;
        }
    }
    amps = (mag * volts - emf * conducting) / ohms;
    if (emf >= volts) {
        amps = (volts - emf) / ohms; /* overdriven: the diodes return current to the supply */
    }
    if (mag == 0.0) {
        double over = fabs(emf) - volts;
        double emf_sign = emf > 0.0 ? 1.0 : (emf < 0.0 ? -1.0 : 0.0);
        amps = -emf_sign * (over > 0.0 ? over : 0.0) / ohms;
    }
    return sign * amps;
}

double kfw_plant_current(const kfw_plant_motor *motor, double duty, double omega)
{
    double p = clip(duty, -1.0, 1.0);
    if (motor->diode) {
        return current_diode(motor, p, omega);
    }
    return (p * motor->battery_voltage_v - motor->back_emf_constant_v_s * omega)
           / motor->resistance_ohm;
}

double kfw_plant_wheel_force(const kfw_plant_motor *motor, double duty, double omega)
{
    double friction = motor->torque_constant_nm_per_a * motor->no_load_current_a;
    double against = clip(omega / FRICTION_SPEED_EPS_RADPS, -1.0, 1.0);
    double torque = motor->torque_constant_nm_per_a * kfw_plant_current(motor, duty, omega)
                    - friction * against;
    double force = motor->gear_efficiency * motor->reduction_ratio * torque
                   / motor->wheel_radius_m;
    return clip(force, -motor->traction_force_n, motor->traction_force_n);
}

static void step_one(const kfw_law *law, kfw_robot *robot, const double *motor_omega,
                     double gyro, uint32_t tick, float duty[4])
{
    float omega[4];
    int j;
    for (j = 0; j < 4; ++j) {
        omega[j] = (float)motor_omega[j];
    }
    kfw_control_step(law, robot, omega, (float)gyro, tick, duty);
}

void kfw_sim_fleet_step(const kfw_law *law, kfw_robot *robots, size_t count,
                        const double *motor_omega, const double *gyro_radps, uint32_t tick,
                        double *duty)
{
    size_t n;
    int j;
    for (n = 0; n < count; ++n) {
        float out[4];
        step_one(law, &robots[n], motor_omega + 4u * n, gyro_radps[n], tick, out);
        for (j = 0; j < 4; ++j) {
            duty[4u * n + (size_t)j] = (double)out[j];
        }
    }
}

void kfw_sim_fleet_step_forces(const kfw_law *law, kfw_robot *robots, size_t count,
                               const kfw_plant_motor *motor, const double *motor_omega,
                               const double *gyro_radps, uint32_t tick, double *force)
{
    size_t n;
    int j;
    for (n = 0; n < count; ++n) {
        float out[4];
        const double *omega = motor_omega + 4u * n;
        step_one(law, &robots[n], omega, gyro_radps[n], tick, out);
        for (j = 0; j < 4; ++j) {
            force[4u * n + (size_t)j] = kfw_plant_wheel_force(motor, (double)out[j], omega[j]);
        }
    }
}

void kfw_sim_fleet_step_bodies(const kfw_law *law, kfw_robot *robots, size_t count,
                               const kfw_plant_motor *motor, const kfw_sim_body *body,
                               const double *records, uint32_t tick, double *forces)
{
    const double limit = body->traction_limit_n;
    const double per_radian = body->reduction_ratio / body->wheel_radius_m;
    size_t n;
    int j;
    for (n = 0; n < count; ++n) {
        const double *rec = records + 6u * n;
        double c = cos(rec[0]), s = sin(rec[0]);
        /* World velocity into the body frame: multiply by exp(-i heading). */
        double bvx = rec[3] * c + rec[4] * s;
        double bvy = rec[4] * c - rec[3] * s;
        double omega = rec[5];
        double motor_omega[4];
        double fx = 0.0, fy = 0.0, torque = 0.0;
        float duty[4];
        for (j = 0; j < 4; ++j) {
            const double *row = body->wheel_matrix[j];
            motor_omega[j] = (bvx * row[0] + bvy * row[1] + omega * row[2]) * per_radian;
        }
        step_one(law, &robots[n], motor_omega, omega, tick, duty);
        for (j = 0; j < 4; ++j) {
            const double *row = body->wheel_matrix[j];
            double f = clip(kfw_plant_wheel_force(motor, (double)duty[j], motor_omega[j]),
                            -limit, limit);
            fx += f * row[0];
            fy += f * row[1];
            torque += f * row[2];
        }
        /* Body frame to world frame: multiply by exp(i heading). */
        forces[3u * n] = fx * c - fy * s;
        forces[3u * n + 1u] = fx * s + fy * c;
        forces[3u * n + 2u] = torque;
    }
}

void kfw_sim_fleet_kick(const kfw_law *law, kfw_robot *robots, size_t count,
                        const uint8_t *sensed, double *speed)
{
    size_t n;
    for (n = 0; n < count; ++n) {
        speed[n] = (double)kfw_kicker_step(law, &robots[n], sensed[n] != 0u);
    }
}
