/*
 * kfw_control.c - the 2 ms control law of the seed (section 3.2, Eqs. 1-14), its command limits
 * (motors, gyro, grip of a curve), saturation with anti-windup, the fail-safe, and the kicker. It follows the numpy reference sim/control.py
 * (ControlLaw._step) line by line, in single precision; docs/firmware.md puts the equations
 * beside this code.
 */
#include <math.h>
#include <string.h>

#include "kickoff_fw.h"

/* Room (A) below which a wheel counts as exhausted (sim/control.py _ROOM_EPS). */
#define ROOM_EPS 1e-12f

static float min_f(float a, float b) { return a < b ? a : b; }

/* tanhf, with the shortcut that beyond |x| = 9.5 the float result is exactly +-1 (1 - tanh(9.5)
 * = 1.1e-8, below half a float ulp of 1): a wheel that is commanded to move at all is far past it,
 * and the library call is the most expensive operation of the step. */
static float sign_tanh(float x)
{
    if (x > 9.5f) {
        return 1.0f;
    }
    if (x < -9.5f) {
        return -1.0f;
    }
    return tanhf(x);
}
static float max_f(float a, float b) { return a > b ? a : b; }

int kfw_law_init(kfw_law *law, const kfw_config *config)
{
    const kfw_config *c = config;
    float sa, ca, sb, cb, length;
    float ata[3][3], inv[3][3], det;
    float contact_per_motor, amps_per_newton;
    int k, j, m;

    if (law == NULL || c == NULL || c->wheel_radius_m <= 0.0f || c->reduction_ratio <= 0.0f
        || c->distance_m <= 0.0f || c->resistance_ohm <= 0.0f
        || c->torque_constant_nm_per_a <= 0.0f || c->back_emf_constant_v_s <= 0.0f
        || c->control_period_s <= 0.0f || c->friction_epsilon_mps <= 0.0f
        || c->table_current_max_a <= 0.0f || c->table_speed_max_radps <= 0.0f
        || c->table_current_points < 2u || c->table_speed_points < 2u
        || c->table_duty == NULL || c->kick_power_levels < 1u || c->kick_full_energy_uj < 1u) {
        return -1;
    }
    memset(law, 0, sizeof *law);
    law->config = *c;

    /* Eq. 2: wheel j at polar angle pi - beta, -alpha, alpha, pi + beta; its row is the
     * counter-clockwise tangent there, (-sin phi, cos phi, L). Row 4 is (sin beta, -cos beta, L),
     * not the seed's printed (sin beta, cos beta, L): see docs/control.md. */
    sa = sinf(c->alpha_rad);
    ca = cosf(c->alpha_rad);
    sb = sinf(c->beta_rad);
    cb = cosf(c->beta_rad);
    length = c->distance_m;
    law->matrix[0][0] = -sb; law->matrix[0][1] = -cb; law->matrix[0][2] = length;
    law->matrix[1][0] = sa;  law->matrix[1][1] = ca;  law->matrix[1][2] = length;
    law->matrix[2][0] = -sa; law->matrix[2][1] = ca;  law->matrix[2][2] = length;
    law->matrix[3][0] = sb;  law->matrix[3][1] = -cb; law->matrix[3][2] = length;

    /* Eq. 5 and Eq. 12 share (A^T A)^-1 A^T, the pseudo-inverse of A. */
    for (k = 0; k < 3; ++k) {
        for (m = 0; m < 3; ++m) {
            float sum = 0.0f;
            for (j = 0; j < 4; ++j) {
                sum += law->matrix[j][k] * law->matrix[j][m];
            }
            ata[k][m] = sum;
        }
    }
    inv[0][0] = ata[1][1] * ata[2][2] - ata[1][2] * ata[2][1];
    inv[0][1] = ata[0][2] * ata[2][1] - ata[0][1] * ata[2][2];
    inv[0][2] = ata[0][1] * ata[1][2] - ata[0][2] * ata[1][1];
    inv[1][0] = ata[1][2] * ata[2][0] - ata[1][0] * ata[2][2];
    inv[1][1] = ata[0][0] * ata[2][2] - ata[0][2] * ata[2][0];
    inv[1][2] = ata[0][2] * ata[1][0] - ata[0][0] * ata[1][2];
    inv[2][0] = ata[1][0] * ata[2][1] - ata[1][1] * ata[2][0];
    inv[2][1] = ata[0][1] * ata[2][0] - ata[0][0] * ata[2][1];
    inv[2][2] = ata[0][0] * ata[1][1] - ata[0][1] * ata[1][0];
    det = ata[0][0] * inv[0][0] + ata[0][1] * inv[1][0] + ata[0][2] * inv[2][0];
    if (!(fabsf(det) > 1e-12f)) {
        return -1;
    }
    contact_per_motor = c->wheel_radius_m / c->reduction_ratio;                 /* Eq. 4 */
    amps_per_newton = c->wheel_radius_m / (c->reduction_ratio * c->torque_constant_nm_per_a);
    for (k = 0; k < 3; ++k) {
        for (j = 0; j < 4; ++j) {
            float p = 0.0f;
            for (m = 0; m < 3; ++m) {
                p += inv[k][m] / det * law->matrix[j][m];
            }
            law->velocity_per_omega[k][j] = p * contact_per_motor;  /* Eqs. 4-5 */
            law->amps_per_force[k][j] = p * amps_per_newton;        /* Eqs. 12-13 */
        }
    }
    for (k = 0; k < 3; ++k) {
        law->integral_max[k] = c->ki_per_s2[k] > 0.0f ? c->integrator_limit[k] / c->ki_per_s2[k]
                                                       : INFINITY;
    }
    law->volts_over_ohms = c->battery_voltage_v / c->resistance_ohm;
    law->emf_over_ohms = c->back_emf_constant_v_s / c->resistance_ohm;
    law->traction_amps = amps_per_newton * c->traction_force_n;
    law->max_contact_speed_mps = contact_per_motor
        * (c->battery_voltage_v * (1.0f - c->voltage_headroom)
           - c->resistance_ohm * c->no_load_current_a) / c->back_emf_constant_v_s;
    law->curve_amps = c->curve_traction_fraction * law->traction_amps;
    law->current_scale = (float)(c->table_current_points - 1u) / (2.0f * c->table_current_max_a);
    law->speed_scale = (float)(c->table_speed_points - 1u) / (2.0f * c->table_speed_max_radps);
    return 0;
}

void kfw_robot_init(kfw_robot *robot, uint8_t team, uint8_t number)
{
    memset(robot, 0, sizeof *robot);
    robot->team = team;
    robot->number = number;
    robot->failsafe = 1u;
}

void kfw_robot_reset(kfw_robot *robot)
{
    uint32_t energy = robot->kick_energy_uj;
    kfw_robot_init(robot, robot->team, robot->number);
    robot->kick_energy_uj = energy;
}

int kfw_set_command(const kfw_law *law, kfw_robot *robot, float speed_mps, float direction_rad,
                    float omega_radps, uint32_t tick)
{
    float v[3], peak = 0.0f, spin, scale = 1.0f;
    int j;
    if (!isfinite(speed_mps) || !isfinite(direction_rad) || !isfinite(omega_radps)
        || speed_mps < 0.0f) {
        return 0;
    }
    v[0] = speed_mps * cosf(direction_rad);
    v[1] = speed_mps * sinf(direction_rad);
    v[2] = omega_radps;
    /* One factor s <= 1 for all three components, so that every wheel can follow and the gyro
     * can measure: an impossible command makes the robot slower, never makes it turn. */
    for (j = 0; j < 4; ++j) {
        float w = fabsf(law->matrix[j][0] * v[0] + law->matrix[j][1] * v[1]
                        + law->matrix[j][2] * v[2]);
        peak = max_f(peak, w);
    }
    spin = fabsf(v[2]);
    if (peak > law->max_contact_speed_mps) {
        scale = law->max_contact_speed_mps / peak;
    }
    if (spin * scale > law->config.gyro_range_radps) {
        scale = min_f(scale, law->config.gyro_range_radps / spin);
    }
    for (j = 0; j < 3; ++j) {
        v[j] *= scale;
    }
    /* The grip of the curve (sim/control.py grip_limit_command): the steady force of Eqs. 9-11,
     * M (-Vy Omega, Vx Omega) plus the gammas, through Eqs. 12-13 as currents, may use at most
     * curve_amps per wheel. The centripetal part grows with s^2 when V is scaled by s, the
     * friction part stays: s^2 = min_j (curve_amps - |i_gamma,j|) / |i_c,j|. */
    {
        float friction[4], gamma[3], centripetal[2], ratio = 1.0f;
        int k;
        for (j = 0; j < 4; ++j) {
            float w = law->matrix[j][0] * v[0] + law->matrix[j][1] * v[1]
                      + law->matrix[j][2] * v[2];
            friction[j] = law->config.wheel_friction_n
                          * sign_tanh(w / law->config.friction_epsilon_mps);
        }
        for (k = 0; k < 3; ++k) {
            float sum = 0.0f;
            for (j = 0; j < 4; ++j) {
                sum += friction[j] * law->matrix[j][k];
            }
            gamma[k] = sum;
        }
        centripetal[0] = -law->config.mass_kg * v[1] * v[2];
        centripetal[1] = law->config.mass_kg * v[0] * v[2];
        for (j = 0; j < 4; ++j) {
            float i_c = fabsf(centripetal[0] * law->amps_per_force[0][j]
                              + centripetal[1] * law->amps_per_force[1][j]);
            float i_g = fabsf(gamma[0] * law->amps_per_force[0][j]
                              + gamma[1] * law->amps_per_force[1][j]
                              + gamma[2] * law->amps_per_force[2][j]);
            float room = max_f(law->curve_amps - i_g, 0.0f);
            if (i_c > 0.0f) {
                ratio = min_f(ratio, room / i_c);
            }
        }
        if (ratio < 1.0f) {
            scale = sqrtf(ratio);
            for (j = 0; j < 3; ++j) {
                v[j] *= scale;
            }
        }
    }
    for (j = 0; j < 3; ++j) {
        robot->command[j] = v[j];
    }
    robot->last_command_tick = tick;
    robot->has_command = 1u;
    return 1;
}

/* Largest s in [0, 1] with -down_j <= s current_j <= up_j on every wheel (up, down > 0). */
static float fit_scale(const float current[4], const float up[4], const float down[4])
{
    float worst = 1.0f;
    int j;
    for (j = 0; j < 4; ++j) {
        float usage = fabsf(current[j]) / (current[j] > 0.0f ? up[j] : down[j]);
        worst = max_f(worst, usage);
    }
    return 1.0f / worst;
}

float kfw_lookup_duty(const kfw_law *law, float current_a, float motor_omega_radps)
{
    const kfw_config *c = &law->config;
    unsigned n_current = c->table_current_points, n_speed = c->table_speed_points;
    float x = (current_a + c->table_current_max_a) * law->current_scale;
    float y = (motor_omega_radps + c->table_speed_max_radps) * law->speed_scale;
    unsigned col, row;
    float tx, ty;
    const float *p;
    /* Clamp to the grid (the table is saturated at its edges anyway). */
    x = min_f(max_f(x, 0.0f), (float)(n_current - 1u));
    y = min_f(max_f(y, 0.0f), (float)(n_speed - 1u));
    col = (unsigned)x;
    row = (unsigned)y;
    if (col > n_current - 2u) {
        col = n_current - 2u;
    }
    if (row > n_speed - 2u) {
        row = n_speed - 2u;
    }
    tx = x - (float)col;
    ty = y - (float)row;
    p = c->table_duty + (size_t)row * n_current + col;
    /* p00 lower current and speed, p01 upper current, p10 upper speed (firmware/motor.py). */
    {
        float p00 = p[0], p01 = p[1], p10 = p[n_current], p11 = p[n_current + 1u];
        return (p00 + tx * (p01 - p00)) + ty * ((p10 - p00) + tx * (p11 - p10 - p01 + p00));
    }
}

void kfw_control_step(const kfw_law *law, kfw_robot *robot, const float motor_omega[4],
                      float gyro_radps, uint32_t tick, float duty[4])
{
    const kfw_config *c = &law->config;
    float velocity[3], error[3], integral[3], accel[3], command[3];
    float wheel_speed, friction[4], feedforward[3], inertial[3];
    float amps_ff[4], amps_rot[4], amps_lin[4], held[4], current[4], low[4], high[4];
    float s_ff = 1.0f, s_rot = 1.0f, s_lin = 1.0f;
    int saturated = 0, held_out = 0;
    int k, j;

    /* Eqs. 4-5: the least-squares body velocity, with the gyro's Omega. */
    for (k = 0; k < 2; ++k) {
        float sum = 0.0f;
        for (j = 0; j < 4; ++j) {
            sum += motor_omega[j] * law->velocity_per_omega[k][j];
        }
        velocity[k] = sum;
    }
    velocity[2] = gyro_radps;

    /* Fail-safe: no valid command for failsafe_ticks periods. Command zero and hold the
     * integrators at zero, so that a stale integral cannot push the robot. */
    robot->failsafe = (uint8_t)(!robot->has_command
                                || (uint32_t)(tick - robot->last_command_tick)
                                       >= c->failsafe_ticks);
    if (robot->failsafe) {
        for (k = 0; k < 3; ++k) {
            robot->command[k] = 0.0f;
            robot->integral[k] = 0.0f;
        }
    }
    for (k = 0; k < 3; ++k) {
        command[k] = robot->command[k];
    }

    /* Eqs. 6-8 with a clamped integrator. */
    for (k = 0; k < 3; ++k) {
        error[k] = command[k] - velocity[k];
        integral[k] = min_f(max_f(robot->integral[k] + error[k] * c->control_period_s,
                                  -law->integral_max[k]), law->integral_max[k]);
        accel[k] = c->kp_per_s[k] * error[k] + c->ki_per_s2[k] * integral[k];
    }

    /* Eqs. 9-11 in three parts (feedforward, angular and linear acceleration) so that saturation
     * can shorten them in that order of priority. The gammas: each wheel's Coulomb friction with
     * the sign of its commanded speed, smoothed by tanh, projected through Eq. 3. */
    for (j = 0; j < 4; ++j) {
        wheel_speed = law->matrix[j][0] * command[0] + law->matrix[j][1] * command[1]
                      + law->matrix[j][2] * command[2];
        friction[j] = c->wheel_friction_n * sign_tanh(wheel_speed / c->friction_epsilon_mps);
    }
    for (k = 0; k < 3; ++k) {
        float sum = 0.0f;
        for (j = 0; j < 4; ++j) {
            sum += friction[j] * law->matrix[j][k];
        }
        feedforward[k] = sum;
    }
    /* The rotating-frame terms (Fx gets -M Vy Omega, Fy gets M Vx Omega), split: the Omega the
     * command explains (the gyro's clipped to between 0 and the commanded Omega) is feedforward,
     * the rest, an uncommanded spin's, goes with the linear force, after the angular
     * acceleration (sim/control.py feedforward_omega, saturation_scales). */
    {
        float omega_ff = min_f(max_f(velocity[2], min_f(command[2], 0.0f)),
                               max_f(command[2], 0.0f));
        float omega_rest = velocity[2] - omega_ff;
        float swapped_x = velocity[1] * -c->mass_kg, swapped_y = velocity[0] * c->mass_kg;
        feedforward[0] += swapped_x * omega_ff;
        feedforward[1] += swapped_y * omega_ff;
        inertial[0] = accel[0] * c->mass_kg + swapped_x * omega_rest;
        inertial[1] = accel[1] * c->mass_kg + swapped_y * omega_rest;
    }
    inertial[2] = accel[2] * c->inertia_kgm2;

    /* Eqs. 12-13 for each part (currents are linear in the force), and what each motor can
     * deliver at its speed (full duty either way) and the floor can take before the wheel slips. */
    for (j = 0; j < 4; ++j) {
        float emf = motor_omega[j] * law->emf_over_ohms;
        amps_ff[j] = feedforward[0] * law->amps_per_force[0][j]
                     + feedforward[1] * law->amps_per_force[1][j]
                     + feedforward[2] * law->amps_per_force[2][j];
        amps_rot[j] = inertial[2] * law->amps_per_force[2][j];
        amps_lin[j] = inertial[0] * law->amps_per_force[0][j]
                      + inertial[1] * law->amps_per_force[1][j];
        high[j] = min_f(law->volts_over_ohms - emf, law->traction_amps);
        low[j] = max_f(-law->volts_over_ohms - emf, -law->traction_amps);
        held[j] = amps_ff[j] + amps_rot[j];
        current[j] = held[j] + amps_lin[j];
        saturated |= current[j] > high[j] || current[j] < low[j];
        held_out |= held[j] > high[j] || held[j] < low[j];
    }

    if (!saturated) {
        for (k = 0; k < 3; ++k) {
            robot->integral[k] = integral[k];
        }
    } else {
        float up[4], down[4];
        if (held_out) {
            /* Serve the feedforward first, then the angular acceleration (holding the heading
             * comes before going fast), then the linear acceleration as a whole (keeping its
             * direction): sim/control.py saturation_scales. */
            float used[4];
            for (j = 0; j < 4; ++j) {
                up[j] = max_f(high[j], ROOM_EPS);
                down[j] = max_f(-low[j], ROOM_EPS);
            }
            s_ff = fit_scale(amps_ff, up, down);
            for (j = 0; j < 4; ++j) {
                used[j] = amps_ff[j] * s_ff;
            }
            {
                float up2[4], down2[4];
                for (j = 0; j < 4; ++j) {
                    up2[j] = max_f(up[j] - used[j], ROOM_EPS);
                    down2[j] = max_f(down[j] + used[j], ROOM_EPS);
                }
                s_rot = fit_scale(amps_rot, up2, down2);
                for (j = 0; j < 4; ++j) {
                    used[j] += amps_rot[j] * s_rot;
                    up2[j] = max_f(up[j] - used[j], ROOM_EPS);
                    down2[j] = max_f(down[j] + used[j], ROOM_EPS);
                }
                s_lin = fit_scale(amps_lin, up2, down2);
            }
            for (j = 0; j < 4; ++j) {
                held[j] = amps_ff[j] * s_ff + amps_rot[j] * s_rot;
            }
        } else {
            /* The common case: only the linear acceleration is too much. */
            for (j = 0; j < 4; ++j) {
                up[j] = max_f(high[j] - held[j], ROOM_EPS);
                down[j] = max_f(held[j] - low[j], ROOM_EPS);
            }
            s_lin = fit_scale(amps_lin, up, down);
        }
        for (j = 0; j < 4; ++j) {
            current[j] = min_f(max_f(held[j] + amps_lin[j] * s_lin, low[j]), high[j]);
        }
        /* Anti-windup: an axis integrates only where its part of the demand was met. */
        if (s_lin >= 1.0f) {
            robot->integral[0] = integral[0];
            robot->integral[1] = integral[1];
        }
        if (s_rot >= 1.0f) {
            robot->integral[2] = integral[2];
        }
    }

    /* Eq. 14 by table look-up. */
    for (j = 0; j < 4; ++j) {
        duty[j] = kfw_lookup_duty(law, current[j], motor_omega[j]);
    }
}

void kfw_fleet_step(const kfw_law *law, kfw_robot *robots, size_t count,
                    const float *motor_omega, const float *gyro_radps, uint32_t tick,
                    float *duty)
{
    size_t n;
    for (n = 0; n < count; ++n) {
        kfw_control_step(law, &robots[n], motor_omega + 4u * n, gyro_radps[n], tick,
                         duty + 4u * n);
    }
}

/* ---- the kicker ------------------------------------------------------------------------------ */

void kfw_set_kick(const kfw_law *law, kfw_robot *robot, uint8_t kick_mode, uint8_t kick_power)
{
    uint8_t levels = law->config.kick_power_levels;
    robot->kick_mode = kick_mode == 1u && kick_power > 0u ? 1u : 0u;
    robot->kick_power = robot->kick_mode ? (kick_power < levels ? kick_power : levels) : 0u;
}

int kfw_kicker_charged(const kfw_law *law, const kfw_robot *robot)
{
    return robot->kick_energy_uj >= law->config.kick_full_energy_uj;
}

void kfw_kicker_fill(const kfw_law *law, kfw_robot *robot)
{
    robot->kick_energy_uj = law->config.kick_full_energy_uj;
}

float kfw_kicker_step(const kfw_law *law, kfw_robot *robot, int ball_sensed)
{
    const kfw_config *c = &law->config;
    float speed = 0.0f;
    if (robot->kick_mode == 1u && robot->kick_power > 0u && !robot->failsafe && ball_sensed
        && kfw_kicker_charged(law, robot)) {
        /* Power k of n draws (k/n)^2 of the full energy, so a full capacitor kicks at k/n of the
         * top speed (the ball's kinetic energy is a fixed fraction of the energy drawn). */
        uint32_t levels = c->kick_power_levels, k = robot->kick_power;
        uint32_t drawn = (uint32_t)((uint64_t)c->kick_full_energy_uj * k * k
                                    / ((uint64_t)levels * levels));
        if (drawn > robot->kick_energy_uj) {
            drawn = robot->kick_energy_uj;
        }
        robot->kick_energy_uj -= drawn;
        speed = c->kick_top_speed_mps
                * sqrtf((float)drawn / (float)c->kick_full_energy_uj);
        robot->kick_mode = 0u;
        robot->kick_power = 0u;
    }
    if (robot->kick_energy_uj < c->kick_full_energy_uj) {
        uint32_t room = c->kick_full_energy_uj - robot->kick_energy_uj;
        robot->kick_energy_uj += c->kick_charge_uj_per_tick < room ? c->kick_charge_uj_per_tick
                                                                   : room;
    }
    return speed;
}
