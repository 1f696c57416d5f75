/*
 * kickoff_fw.h - the Kickoff robot firmware: radio task, 2 ms control law and fail-safe.
 *
 * This is the one public header of the firmware in firmware/src/. It is C99, uses single-precision
 * floats only, allocates nothing, and needs nothing beyond the C library (math.h, string.h).
 * There is no RTOS: the three tasks of the seed paper (section 3.2) are plain functions that a
 * main loop or the timer interrupts call, and that the host tests and the simulator call the same
 * way:
 *
 *   kfw_radio_receive()   the radio task (every 16.7 ms): decode the 32-byte packet of
 *                         docs/radio.md, take this robot's slot, correct a single-bit error,
 *                         reject an uncorrectable command;
 *   kfw_control_step()    the feedback-control task (every 2 ms): wheel speeds and gyro in, four
 *                         duty ratios out, by Eqs. 1-14 of the seed (docs/firmware.md);
 *   fail-safe             inside kfw_control_step(): no valid command for failsafe_ticks
 *                         control periods (100 ms) stops the robot and clears the integrators;
 *   kfw_kicker_step()     the kicker, after each control step: the capacitor charges, and an
 *                         armed kick fires when the ball sensor sees the ball and it is charged.
 *
 * Time is counted in control periods ("ticks", 2 ms). Tick counters may wrap around (uint32_t,
 * after 99 days at 500 Hz); all comparisons use unsigned differences.
 *
 * The executable specification of the control law is the numpy model sim/control.py; the C code
 * follows it line by line (tests/firmware/ check the two against each other).
 */
#ifndef KICKOFF_FW_H
#define KICKOFF_FW_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- radio (docs/radio.md) ---------------------------------------------------------------- */

#define KFW_PACKET_SIZE 32u      /* bytes per radio packet: 2 header + 5 slots of 6 */
#define KFW_SLOT_SIZE 6u         /* ecc_hi, ecc_lo, speed, direction, omega, switches */
#define KFW_SLOTS_PER_PACKET 5u
#define KFW_SYNC 0xD5u           /* byte 0 of every packet */

/* Verdict on one 6-byte slot (docs/radio.md section 6). */
typedef enum {
    KFW_SLOT_OK = 0,        /* syndrome 0: use the slot */
    KFW_SLOT_CORRECTED = 1, /* one bit was wrong and has been flipped back */
    KFW_SLOT_REJECTED = 2   /* two or more bits wrong: do not act on it */
} kfw_slot_status;

/* The integer wire fields of one slot (docs/radio.md section 4). */
typedef struct {
    uint8_t speed;        /* 16 mm/s per code */
    uint8_t direction;    /* 2 pi / 256 rad per code, 0 = robot front, counter-clockwise */
    int8_t omega;         /* 0.1 rad/s per code, -127..127 (a received -128 reads as -127) */
    uint8_t kick_mode;    /* 0..3 */
    uint8_t kick_power;   /* 0..15 */
    uint8_t dribble_mode; /* 0..3 */
} kfw_slot_fields;

/* Header of a packet: team (0 blue, 1 yellow), page (0: robots 1-5, 1: robot 6), sequence. */
typedef struct {
    uint8_t team;
    uint8_t page;
    uint8_t sequence;
} kfw_header;

/* Result of kfw_radio_receive() for this robot. */
typedef enum {
    KFW_RX_ACCEPTED = 0,       /* a valid (ok or corrected) command was taken */
    KFW_RX_BAD_LENGTH = 1,     /* not 32 bytes */
    KFW_RX_BAD_SYNC = 2,       /* byte 0 is not 0xD5 */
    KFW_RX_BAD_HEADER = 3,     /* byte 1 fails its check nibble */
    KFW_RX_OTHER_TEAM = 4,     /* a packet for the other team: ignored */
    KFW_RX_OTHER_PAGE = 5,     /* this page does not carry this robot's number */
    KFW_RX_SLOT_REJECTED = 6   /* this robot's slot is uncorrectable: like a lost packet */
} kfw_rx_result;

/* The parity-check column of codeword bit 0..47 (16 bits; 0 for a bit outside the code). */
uint16_t kfw_ecc_column(unsigned bit);

/* The 16 check bits of a 32-bit data word (speed << 24 | direction << 16 | omega << 8 | sw). */
uint16_t kfw_ecc_check_word(uint32_t data);

/* Check, correct and decode one slot. *corrected_bit gets the corrected codeword bit (0..47) or
 * -1; *fields gets the decoded fields (all zero when rejected). Either pointer may be NULL. */
kfw_slot_status kfw_decode_slot(const uint8_t slot[6], kfw_slot_fields *fields,
                                int *corrected_bit);

/* Validate the two header bytes: -1 (and *header filled, if not NULL) when valid, else the
 * offset of the first wrong byte, 0 (sync) or 1 (team/page/sequence check). */
int kfw_decode_header(const uint8_t bytes[2], kfw_header *header);

/* ---- configuration ---------------------------------------------------------------------------- */

/*
 * Everything the control law needs about the robot, in SI units (framework/world/robot.toml).
 * The firmware built for the robot uses kfw_default_config(), generated from robot.toml by
 * `python -m firmware.generate` into firmware/src/kfw_default_config.c; the simulator's binding
 * fills one from any RobotParameters.
 */
typedef struct {
    /* geometry (Eq. 2) and drive train (Eqs. 4, 13) */
    float alpha_rad;          /* front wheel axes from +Xr */
    float beta_rad;           /* rear wheel axes from -Xr */
    float distance_m;         /* L, centre to wheel contact point */
    float wheel_radius_m;     /* r */
    float reduction_ratio;    /* N */
    /* body (Eqs. 9-11) */
    float mass_kg;            /* M */
    float inertia_kgm2;       /* I */
    /* motor and bridge (Eqs. 13-14, the current limits) */
    float torque_constant_nm_per_a;  /* K_t */
    float back_emf_constant_v_s;     /* k_e, V per rad/s of the motor shaft */
    float resistance_ohm;            /* R */
    float battery_voltage_v;         /* V */
    float no_load_current_a;         /* I0 */
    float traction_force_n;          /* largest contact force before a wheel slips */
    float gyro_range_radps;          /* fastest rotation the gyro measures: commands are cut there */
    /* PI feedback (Eqs. 6-8), per axis x, y, theta */
    float kp_per_s[3];
    float ki_per_s2[3];
    float integrator_limit[3];       /* |kI * dt * sum(e)| never exceeds this (m/s^2, rad/s^2) */
    /* friction compensation (the gammas of Eqs. 9-11) and the speed headroom */
    float wheel_friction_n;
    float friction_epsilon_mps;
    float voltage_headroom;
    float curve_traction_fraction;   /* a curve's steady wheel force may use this much traction */
    /* timing */
    float control_period_s;          /* dt, 2 ms */
    uint32_t failsafe_ticks;         /* no valid command for this many control periods: stop */
    /* the g^-1(i, omega) table of Eq. 14: row k = motor speed, column j = current */
    float table_current_max_a;
    float table_speed_max_radps;
    uint16_t table_current_points;
    uint16_t table_speed_points;
    const float *table_duty;         /* speed_points * current_points values, row-major */
    /* the kicker (docs/firmware.md "The kicker"): a capacitor charged at constant power */
    float kick_top_speed_mps;        /* ball speed of a full-power kick from a full capacitor */
    uint32_t kick_full_energy_uj;    /* C U^2 / 2 in microjoules (63.36 J: 63360000) */
    uint32_t kick_charge_uj_per_tick;/* charger power times dt, microjoules per control period */
    uint8_t kick_power_levels;       /* kick power 1..levels; level k draws (k/levels)^2 of full */
} kfw_config;

/* The configuration generated from robot.toml (the robot this firmware is built for). */
const kfw_config *kfw_default_config(void);

/* Constants derived once from a configuration (matrices of Eqs. 2, 5, 12; limits). Read-only
 * while the robots run; one is shared by all robots of one type. */
typedef struct {
    kfw_config config;
    float matrix[4][3];            /* A of Eq. 2 */
    float velocity_per_omega[3][4];/* (r/N) (A^T A)^-1 A^T: Eqs. 4-5 in one product */
    float amps_per_force[3][4];    /* Eqs. 12-13: currents of a body force (Fx, Fy, N) */
    float integral_max[3];         /* integrator clamp, limit / kI */
    float max_contact_speed_mps;   /* fastest wheel contact speed a command may ask for */
    float curve_amps;              /* steady current a curve may use per wheel (grip limit) */
    float volts_over_ohms;         /* V / R */
    float emf_over_ohms;           /* k_e / R */
    float traction_amps;           /* current at the traction limit */
    float current_scale;           /* table columns per A */
    float speed_scale;             /* table rows per rad/s */
} kfw_law;

/* Derive the law's constants from *config (copied). Returns 0, or -1 if the configuration is
 * unusable (non-positive sizes or periods, a singular geometry, a table of fewer than 2 points). */
int kfw_law_init(kfw_law *law, const kfw_config *config);

/* ---- one robot ----------------------------------------------------------------------------- */

/* The mutable state of one robot's firmware. */
typedef struct {
    float command[3];       /* commanded (Vx, Vy, Omega) after the speed limit, m/s, rad/s */
    float integral[3];      /* dt * sum(Vc - V) of Eqs. 6-8, per axis */
    uint32_t last_command_tick; /* tick of the last valid command */
    uint8_t has_command;    /* 0 until the first valid command (fail-safe) */
    uint8_t team;           /* 0 blue, 1 yellow: the packets this robot listens to */
    uint8_t number;         /* robot number 1..6 (RoboNum): its slot */
    uint8_t failsafe;       /* 1 if the last control step was in fail-safe */
    uint8_t kick_mode;      /* of the last valid command: 1 = kick when the ball touches */
    uint8_t kick_power;     /* of the last valid command, 0..kick_power_levels */
    uint32_t kick_energy_uj;/* energy in the kicker's capacitor, microjoules */
} kfw_robot;

/* A robot with no command yet (in fail-safe), listening to team `team`, number `number`, its
 * kicker's capacitor empty (as at power-up). */
void kfw_robot_init(kfw_robot *robot, uint8_t team, uint8_t number);

/* Forget command, kick request and integrators: fail-safe again. The capacitor keeps its charge. */
void kfw_robot_reset(kfw_robot *robot);

/*
 * Take a velocity command (the radio's, in SI units) at tick `tick`. Valid when all three
 * numbers are finite and the speed is not negative; then it is scaled down as a whole to what the
 * motors and the gyro allow, and again until the curve's steady wheel forces fit
 * curve_traction_fraction of the traction (direction and curvature kept), and stored. Returns 1 if taken, 0 if
 * invalid (ignored: the previous command stays and the fail-safe clock keeps running).
 */
int kfw_set_command(const kfw_law *law, kfw_robot *robot, float speed_mps, float direction_rad,
                    float omega_radps, uint32_t tick);

/* Take the kicker fields of a valid command (the radio task does it with every slot it takes):
 * kick mode 1 arms the kicker at power `kick_power` (clipped to kick_power_levels); any other
 * mode, or power 0, disarms it. */
void kfw_set_kick(const kfw_law *law, kfw_robot *robot, uint8_t kick_mode, uint8_t kick_power);

/*
 * The kicker, once per control period after kfw_control_step() (which decides the fail-safe).
 * If the kicker is armed, the robot is not in fail-safe, the ball sensor sees the ball and the
 * capacitor is charged (full), the solenoids fire: power k draws (k / levels)^2 of the full
 * energy and the ball leaves at top_speed * sqrt(drawn / full) m/s, which is returned; the
 * request is used up (a new command re-arms it). Otherwise nothing fires (0 is returned): a kick
 * while charging does nothing. Then the charger adds its charge of one period, up to full.
 */
float kfw_kicker_step(const kfw_law *law, kfw_robot *robot, int ball_sensed);

/* 1 if the kicker's capacitor is charged (full), else 0. */
int kfw_kicker_charged(const kfw_law *law, const kfw_robot *robot);

/* Charge the capacitor fully at once (a robot switched on well before the match). */
void kfw_kicker_fill(const kfw_law *law, kfw_robot *robot);

/* The radio task: decode `length` received bytes; if they are a valid packet for this robot's
 * team and page and its slot is ok or corrected, take the command at tick `tick`. */
kfw_rx_result kfw_radio_receive(const kfw_law *law, kfw_robot *robot, const uint8_t *bytes,
                                size_t length, uint32_t tick);

/*
 * The control task, once per control period: motor shaft speeds (rad/s, wheels in the order of
 * Eq. 2: rear left, front right, front left, rear right) and the gyro's yaw rate (rad/s) in, four
 * duty ratios in [-1, 1] out. `tick` is the current control period.
 */
void kfw_control_step(const kfw_law *law, kfw_robot *robot, const float motor_omega[4],
                      float gyro_radps, uint32_t tick, float duty[4]);

/* kfw_control_step() for `count` robots: motor_omega holds 4 values per robot, gyro 1, duty 4. */
void kfw_fleet_step(const kfw_law *law, kfw_robot *robots, size_t count,
                    const float *motor_omega, const float *gyro_radps, uint32_t tick,
                    float *duty);

/* Eq. 14 by table look-up: bilinear interpolation in g^-1, inputs clamped to the grid. */
float kfw_lookup_duty(const kfw_law *law, float current_a, float motor_omega_radps);

#ifdef __cplusplus
}
#endif

#endif /* KICKOFF_FW_H */
