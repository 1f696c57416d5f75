/*
 * test_control.c - the control law of kfw_control.c against numbers worked out by hand from the
 * geometry and the datasheet values of framework/world/robot.toml (57 deg, 45 deg, L = 80 mm,
 * r = 30.5 mm, N = 7.916, R = 4.33 ohm, K_t = 13.2 mNm/A, k_n = 724 rpm/V, 14.8 V).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "kickoff_fw.h"

#define PI 3.14159265358979324
static kfw_law law;

static const double SA = 0.83867056794542405; /* sin 57 deg */
static const double CA = 0.54463903501502708; /* cos 57 deg */
static const double SB = 0.70710678118654752; /* sin 45 deg = cos 45 deg */
static const double K_E = 60.0 / (2.0 * PI * 724.0); /* V s/rad */

static void test_matrix_rows_by_hand(void)
{
    CHECK_CLOSE(law.matrix[0][0], -SB, 1e-6); CHECK_CLOSE(law.matrix[0][1], -SB, 1e-6);
    CHECK_CLOSE(law.matrix[1][0], SA, 1e-6);  CHECK_CLOSE(law.matrix[1][1], CA, 1e-6);
    CHECK_CLOSE(law.matrix[2][0], -SA, 1e-6); CHECK_CLOSE(law.matrix[2][1], CA, 1e-6);
    CHECK_CLOSE(law.matrix[3][0], SB, 1e-6);  CHECK_CLOSE(law.matrix[3][1], -SB, 1e-6);
    CHECK_CLOSE(law.matrix[0][2], 0.080, 1e-7); CHECK_CLOSE(law.matrix[3][2], 0.080, 1e-7);
}

static void test_least_squares_inverts_the_kinematics(void)
{
    /* (r/N) P times (N/r) A is the identity (Eq. 5 undoes Eqs. 1 and 4). */
    int k, m, j;
    for (k = 0; k < 3; ++k) {
        for (m = 0; m < 3; ++m) {
            double sum = 0.0;
            for (j = 0; j < 4; ++j) {
                sum += law.velocity_per_omega[k][j] * law.matrix[j][m] * 7.916 / 0.0305;
            }
            CHECK_CLOSE(sum, k == m ? 1.0 : 0.0, 2e-6);
        }
    }
}

static void test_max_contact_speed_by_hand(void)
{
    /* (V (1 - 3 %) - R I0) / k_e, times r / N. */
    double expected = (14.8 * 0.97 - 4.33 * 0.046) / K_E * 0.0305 / 7.916;
    CHECK_CLOSE(law.max_contact_speed_mps, expected, 1e-5);
    CHECK_CLOSE(law.traction_amps, 0.7 * 2.2 * 9.80665 / 4 * 0.0305 / (7.916 * 0.0132), 1e-5);
}

static void test_lookup_is_exact_where_the_model_is_linear(void)
{
    /* The synchronous bridge gives p = (R i + k_e w) / V, linear in i and w, so bilinear
     * interpolation reproduces it anywhere the table is not saturated. */
    double cases[][2] = {{0.5, 300.0}, {-0.37, -120.0}, {0.0, 0.0}, {1.2, -400.0}};
    size_t k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        double expected = (4.33 * cases[k][0] + K_E * cases[k][1]) / 14.8;
        CHECK_CLOSE(kfw_lookup_duty(&law, (float)cases[k][0], (float)cases[k][1]), expected, 2e-6);
    }
    /* Saturated far outside the grid: full duty, clamped. */
    CHECK_CLOSE(kfw_lookup_duty(&law, 50.0f, 5000.0f), 1.0, 0.0);
    CHECK_CLOSE(kfw_lookup_duty(&law, -50.0f, -5000.0f), -1.0, 0.0);
}

static void test_standing_robot_without_command_stays_still(void)
{
    kfw_robot robot;
    float omega[4] = {0.0f, 0.0f, 0.0f, 0.0f}, duty[4] = {9, 9, 9, 9};
    int j;
    kfw_robot_init(&robot, 0, 1);
    kfw_control_step(&law, &robot, omega, 0.0f, 0u, duty);
    CHECK(robot.failsafe == 1u);
    for (j = 0; j < 4; ++j) CHECK_CLOSE(duty[j], 0.0, 1e-7);
}

static void test_cruising_current_is_the_projected_friction(void)
{
    /* Moving at exactly the commanded 1 m/s forward: no error, no acceleration; what is left is
     * the friction compensation. Each wheel's friction 0.158 N sign(A[j][0]) = 0.158 (-1, 1, -1, 1)
     * is orthogonal to the y and rotation columns, so Eq. 12 returns its projection on column 0:
     * f = 0.158 * 2 (sa + sb) / (2 (sa^2 + sb^2)) * A[:, 0]. */
    kfw_robot robot;
    float omega[4], duty[4];
    double scale = 0.158 * (SA + SB) / (SA * SA + SB * SB);
    double column[4] = {-SB, SA, -SA, SB};
    double amps_per_newton = 0.0305 / (7.916 * 0.0132);
    int j;
    kfw_robot_init(&robot, 0, 1);
    CHECK(kfw_set_command(&law, &robot, 1.0f, 0.0f, 0.0f, 0u) == 1);
    for (j = 0; j < 4; ++j) omega[j] = (float)(column[j] * 7.916 / 0.0305);
    kfw_control_step(&law, &robot, omega, 0.0f, 1u, duty);
    CHECK(robot.failsafe == 0u);
    for (j = 0; j < 4; ++j) {
        /* tanh(0.70711 / 0.02) = 1 - 4e-31: the sign, to float precision. */
        double current = scale * column[j] * amps_per_newton;
        double expected = (4.33 * current + K_E * omega[j]) / 14.8;
        CHECK_CLOSE(duty[j], expected, 2e-6);
    }
    for (j = 0; j < 3; ++j) CHECK_CLOSE(robot.integral[j], 0.0, 1e-9);
}

static void test_failsafe_after_exactly_50_ticks(void)
{
    /* Cruising at 0.99 m/s on a 1 m/s command: a small error, so the integrator runs. */
    kfw_robot robot;
    float omega[4], duty[4];
    double column[4] = {-SB, SA, -SA, SB};
    int j;
    for (j = 0; j < 4; ++j) omega[j] = (float)(0.99 * column[j] * 7.916 / 0.0305);
    kfw_robot_init(&robot, 0, 2);
    CHECK(kfw_set_command(&law, &robot, 1.0f, 0.0f, 0.0f, 1000u) == 1);
    kfw_control_step(&law, &robot, omega, 0.0f, 1049u, duty);
    CHECK(robot.failsafe == 0u && robot.command[0] > 0.99f);
    CHECK_CLOSE(robot.integral[0], 0.01 * 0.002, 1e-7);
    kfw_control_step(&law, &robot, omega, 0.0f, 1050u, duty);
    CHECK(robot.failsafe == 1u && robot.command[0] == 0.0f && robot.integral[0] == 0.0f);
    /* The tick counter wrapping around does not confuse the clock. */
    CHECK(kfw_set_command(&law, &robot, 1.0f, 0.0f, 0.0f, 0xFFFFFFF0u) == 1);
    kfw_control_step(&law, &robot, omega, 0.0f, 0x10u, duty);
    CHECK(robot.failsafe == 0u);
    kfw_control_step(&law, &robot, omega, 0.0f, 0x22u, duty);
    CHECK(robot.failsafe == 1u);
}

static void test_invalid_commands_are_ignored(void)
{
    kfw_robot robot;
    kfw_robot_init(&robot, 0, 1);
    CHECK(kfw_set_command(&law, &robot, -1.0f, 0.0f, 0.0f, 5u) == 0);
    CHECK(kfw_set_command(&law, &robot, NAN, 0.0f, 0.0f, 5u) == 0);
    CHECK(kfw_set_command(&law, &robot, 1.0f, INFINITY, 0.0f, 5u) == 0);
    CHECK(kfw_set_command(&law, &robot, 1.0f, 0.0f, -INFINITY, 5u) == 0);
    CHECK(!robot.has_command);
}

static void test_impossible_command_keeps_its_direction(void)
{
    /* 10 m/s at 30 deg: scaled down so that the fastest wheel runs at the limit, direction kept. */
    kfw_robot robot;
    double peak = 0.0, wanted = 30.0 * PI / 180.0;
    int j;
    kfw_robot_init(&robot, 0, 1);
    CHECK(kfw_set_command(&law, &robot, 10.0f, (float)wanted, 0.0f, 0u) == 1);
    CHECK_CLOSE(atan2(robot.command[1], robot.command[0]), wanted, 1e-6);
    for (j = 0; j < 4; ++j) {
        double w = fabs(law.matrix[j][0] * robot.command[0] + law.matrix[j][1] * robot.command[1]);
        peak = w > peak ? w : peak;
    }
    CHECK_CLOSE(peak, law.max_contact_speed_mps, 1e-5);
    /* A spin beyond the gyro's 5.236 rad/s is cut to it. */
    CHECK(kfw_set_command(&law, &robot, 0.0f, 0.0f, -8.0f, 0u) == 1);
    CHECK_CLOSE(robot.command[2], -5.236, 1e-6);
}

static void test_tight_curve_is_scaled_to_the_grip(void)
{
    /* 1 m/s with 4 rad/s needs M V Omega = 8.8 N sideways, 0.39944 x 8.8 = 3.515 N a wheel by
     * Eq. 12, against 80 % of the 3.776 N traction: scaled by s = 0.9005 (sim/control.py,
     * tests/sim/test_control_law.py work it out), direction and curvature kept. */
    kfw_robot robot;
    kfw_robot_init(&robot, 0, 1);
    CHECK(kfw_set_command(&law, &robot, 1.0f, 0.0f, 4.0f, 0u) == 1);
    CHECK_CLOSE(robot.command[0], 0.9005, 5e-4);
    CHECK_CLOSE(robot.command[1], 0.0, 1e-7);
    CHECK_CLOSE(robot.command[2] / robot.command[0], 4.0, 1e-5);
    /* 1 m/s with 2 rad/s (4.4 N) fits and is left alone. */
    CHECK(kfw_set_command(&law, &robot, 1.0f, 0.0f, 2.0f, 0u) == 1);
    CHECK_CLOSE(robot.command[0], 1.0, 1e-7);
    CHECK_CLOSE(robot.command[2], 2.0, 1e-7);
}

static void test_kicker_fires_only_when_charged(void)
{
    /* 2200 uF at 240 V: 63.36 J; 31.68 W refill 63 360 uJ per 2 ms: 1000 periods from empty. */
    kfw_robot robot;
    const float omega[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    float duty[4];
    uint32_t tick;
    int fired = 0;
    kfw_robot_init(&robot, 0, 1);
    CHECK(law.config.kick_full_energy_uj == 63360000u);
    CHECK(law.config.kick_charge_uj_per_tick == 63360u);
    for (tick = 0; tick < 1000u; ++tick) {
        kfw_set_command(&law, &robot, 0.0f, 0.0f, 0.0f, tick);
        kfw_control_step(&law, &robot, omega, 0.0f, tick, duty);
        kfw_set_kick(&law, &robot, 1u, 15u);
        fired |= kfw_kicker_step(&law, &robot, 1) > 0.0f;   /* charging: nothing happens */
    }
    CHECK(!fired);
    CHECK(kfw_kicker_charged(&law, &robot));
    CHECK_CLOSE(kfw_kicker_step(&law, &robot, 1), 10.0, 1e-6);  /* the seed's 10 m/s */
    CHECK(!kfw_kicker_charged(&law, &robot));
    kfw_kicker_fill(&law, &robot);
    kfw_set_kick(&law, &robot, 1u, 7u);                           /* 7 / 15 of the top speed */
    CHECK_CLOSE(kfw_kicker_step(&law, &robot, 1), 10.0 * 7.0 / 15.0, 1e-5);
    kfw_kicker_fill(&law, &robot);
    kfw_set_kick(&law, &robot, 1u, 15u);
    CHECK(kfw_kicker_step(&law, &robot, 0) == 0.0f);             /* no ball at the kicker */
}

static void test_saturated_step_freezes_the_integrators(void)
{
    /* From rest, a 2 m/s step asks for far more than traction allows: the linear part is cut
     * (s_lin < 1), so the x and y integrators hold; every wheel stays within its limits. */
    kfw_robot robot;
    float omega[4] = {0, 0, 0, 0}, duty[4];
    int j;
    kfw_robot_init(&robot, 0, 1);
    CHECK(kfw_set_command(&law, &robot, 2.0f, 0.0f, 0.0f, 0u) == 1);
    kfw_control_step(&law, &robot, omega, 0.0f, 1u, duty);
    CHECK(robot.integral[0] == 0.0f && robot.integral[1] == 0.0f);
    for (j = 0; j < 4; ++j) {
        /* At rest the duty for the traction-limited current is R i_max / V. */
        CHECK(fabs(duty[j]) <= 4.33 * law.traction_amps / 14.8 + 1e-6);
    }
    /* The front wheels (sin 57 deg, the larger share) are the ones at the limit. */
    CHECK_CLOSE(fabs(duty[1]), 4.33 * law.traction_amps / 14.8, 1e-5);
}

static void test_tanh_is_exactly_one_where_the_step_skips_it(void)
{
    /* kfw_control.c skips tanhf beyond |x| = 9.5, where the float result is exactly +-1. */
    float x;
    for (x = 9.5f; x < 30.0f; x += 0.25f) {
        CHECK(tanhf(x) == 1.0f && tanhf(-x) == -1.0f);
    }
}

static void test_bad_configuration_is_refused(void)
{
    kfw_config bad = *kfw_default_config();
    kfw_law other;
    bad.table_duty = NULL;
    CHECK(kfw_law_init(&other, &bad) == -1);
    bad = *kfw_default_config();
    bad.resistance_ohm = 0.0f;
    CHECK(kfw_law_init(&other, &bad) == -1);
}

int main(void)
{
    if (kfw_law_init(&law, kfw_default_config()) != 0) {
        fprintf(stderr, "kfw_law_init failed on the default configuration\n");
        return 1;
    }
    test_matrix_rows_by_hand();
    test_least_squares_inverts_the_kinematics();
    test_max_contact_speed_by_hand();
    test_lookup_is_exact_where_the_model_is_linear();
    test_standing_robot_without_command_stays_still();
    test_cruising_current_is_the_projected_friction();
    test_failsafe_after_exactly_50_ticks();
    test_invalid_commands_are_ignored();
    test_impossible_command_keeps_its_direction();
    test_tight_curve_is_scaled_to_the_grip();
    test_kicker_fires_only_when_charged();
    test_saturated_step_freezes_the_integrators();
    test_tanh_is_exactly_one_where_the_step_skips_it();
    test_bad_configuration_is_refused();
    return CHECK_REPORT("test_control");
}
