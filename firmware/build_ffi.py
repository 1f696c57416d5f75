"""cffi build script of the firmware binding: compiles the C firmware into ``firmware._kfw``.

Run by the normal install (``setup.py`` lists it in ``cffi_modules``; ``pip install -e .`` or
``make .venv/.installed``). To rebuild by hand after editing the C sources::

    python firmware/build_ffi.py        # writes firmware/_kfw.*.so next to this file
"""

from __future__ import annotations

from pathlib import Path

from cffi import FFI

HERE = Path(__file__).resolve().parent

CDEF = """
typedef struct {
    float alpha_rad; float beta_rad; float distance_m; float wheel_radius_m;
    float reduction_ratio; float mass_kg; float inertia_kgm2;
    float torque_constant_nm_per_a; float back_emf_constant_v_s; float resistance_ohm;
    float battery_voltage_v; float no_load_current_a; float traction_force_n;
    float gyro_range_radps;
    float kp_per_s[3]; float ki_per_s2[3]; float integrator_limit[3];
    float wheel_friction_n; float friction_epsilon_mps; float voltage_headroom;
    float curve_traction_fraction;
    float control_period_s; uint32_t failsafe_ticks;
    float table_current_max_a; float table_speed_max_radps;
    uint16_t table_current_points; uint16_t table_speed_points;
    const float *table_duty;
    float kick_top_speed_mps; uint32_t kick_full_energy_uj; uint32_t kick_charge_uj_per_tick;
    uint8_t kick_power_levels;
} kfw_config;

typedef struct {
    kfw_config config;
    float matrix[4][3];
    float velocity_per_omega[3][4];
    float amps_per_force[3][4];
    float integral_max[3];
    float max_contact_speed_mps;
    ...;
} kfw_law;

typedef struct {
    float command[3];
    float integral[3];
    uint32_t last_command_tick;
    uint8_t has_command;
    uint8_t team;
    uint8_t number;
    uint8_t failsafe;
    uint8_t kick_mode;
    uint8_t kick_power;
    uint32_t kick_energy_uj;
} kfw_robot;

typedef struct {
    uint8_t speed; uint8_t direction; int8_t omega;
    uint8_t kick_mode; uint8_t kick_power; uint8_t dribble_mode;
} kfw_slot_fields;

typedef struct {
    double battery_voltage_v; double resistance_ohm; double inductance_h;
    double torque_constant_nm_per_a; double back_emf_constant_v_s; double no_load_current_a;
    double pwm_period_s; int diode; double reduction_ratio; double gear_efficiency;
    double wheel_radius_m; double traction_force_n;
} kfw_plant_motor;

const kfw_config *kfw_default_config(void);
int kfw_law_init(kfw_law *law, const kfw_config *config);
void kfw_robot_init(kfw_robot *robot, uint8_t team, uint8_t number);
void kfw_robot_reset(kfw_robot *robot);
int kfw_set_command(const kfw_law *law, kfw_robot *robot, float speed_mps, float direction_rad,
                    float omega_radps, uint32_t tick);
int kfw_radio_receive(const kfw_law *law, kfw_robot *robot, const uint8_t *bytes,
                      size_t length, uint32_t tick);
int kfw_decode_slot(const uint8_t slot[6], kfw_slot_fields *fields, int *corrected_bit);
void kfw_control_step(const kfw_law *law, kfw_robot *robot, const float motor_omega[4],
                      float gyro_radps, uint32_t tick, float duty[4]);
float kfw_lookup_duty(const kfw_law *law, float current_a, float motor_omega_radps);
void kfw_set_kick(const kfw_law *law, kfw_robot *robot, uint8_t kick_mode, uint8_t kick_power);
float kfw_kicker_step(const kfw_law *law, kfw_robot *robot, int ball_sensed);
int kfw_kicker_charged(const kfw_law *law, const kfw_robot *robot);
void kfw_kicker_fill(const kfw_law *law, kfw_robot *robot);
void kfw_sim_fleet_kick(const kfw_law *law, kfw_robot *robots, size_t count,
                        const uint8_t *sensed, double *speed);
double kfw_plant_wheel_force(const kfw_plant_motor *motor, double duty, double omega);
void kfw_sim_fleet_step(const kfw_law *law, kfw_robot *robots, size_t count,
                        const double *motor_omega, const double *gyro_radps, uint32_t tick,
                        double *duty);
void kfw_sim_fleet_step_forces(const kfw_law *law, kfw_robot *robots, size_t count,
                               const kfw_plant_motor *motor, const double *motor_omega,
                               const double *gyro_radps, uint32_t tick, double *force);
typedef struct {
    double wheel_matrix[4][3]; double wheel_radius_m; double reduction_ratio;
    double traction_limit_n;
} kfw_sim_body;
void kfw_sim_fleet_step_bodies(const kfw_law *law, kfw_robot *robots, size_t count,
                               const kfw_plant_motor *motor, const kfw_sim_body *body,
                               const double *records, uint32_t tick, double *forces);
"""

_SOURCES = ["src/kfw_radio.c", "src/kfw_control.c", "src/kfw_default_config.c", "sim/kfw_sim.c"]


def make_builder(prefix: str = "firmware") -> FFI:
    """The cffi builder; ``prefix`` is the firmware directory as the compiler should see it."""
    builder = FFI()
    builder.cdef(CDEF)
    builder.set_source(
        "firmware._kfw",
        '#include "kickoff_fw.h"\n#include "kfw_sim.h"\n',
        sources=[f"{prefix}/{name}" for name in _SOURCES],
        include_dirs=[f"{prefix}/include", f"{prefix}/sim"],
        extra_compile_args=["-std=c99", "-O2"],
        libraries=["m"],
    )
    return builder


# setup.py runs the build from the repository root, so relative paths work there.
ffibuilder = make_builder()

if __name__ == "__main__":
    import shutil
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        built = make_builder(str(HERE)).compile(tmpdir=scratch, verbose=False)
        target = HERE / Path(built).name
        # Only one build may sit beside the package, or Python picks by suffix, not by age.
        for stale in HERE.glob("_kfw.*.so"):
            stale.unlink()
        shutil.copy(built, target)
    print(f"built {target}")
