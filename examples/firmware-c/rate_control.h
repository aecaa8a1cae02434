/*
 * The body-rate controller of quadsitl, written in C from the equations in README.md, as a
 * firmware team would port it. Doubles throughout; no allocation, no I/O, no globals.
 */
#ifndef RATE_CONTROL_H
#define RATE_CONTROL_H

/* Gains and limits per axis (roll, pitch, yaw), from the PX4 parameters. */
struct rate_control_gains {
    double p[3];       /* MC_xRATE_K * MC_xRATE_P, normalized torque per rad/s */
    double i[3];       /* MC_xRATE_K * MC_xRATE_I, normalized torque per rad */
    double d[3];       /* MC_xRATE_K * MC_xRATE_D, normalized torque per rad/s^2 */
    double ff[3];      /* MC_xRATE_FF, normalized torque per rad/s */
    double int_lim[3]; /* MC_xR_INT_LIM, normalized torque */
    double d_cutoff_hz; /* MC_DTERM_CUTOFF, Hz (0: no filter) */
};

/* What the controller carries from one step to the next. */
struct rate_control_state {
    double integral[3]; /* normalized torque */
    double rate_prev[3]; /* the previous finite rate sample, rad/s */
    int has_prev;        /* rate_prev holds a sample */
    double rate_dot[3];  /* low-passed derivative of the rate, rad/s^2 */
};

/* The allocator's report on the previous step. */
struct rate_control_saturation {
    int positive[3];        /* torque fell short of a more positive request */
    int negative[3];        /* torque fell short of a more negative request */
    double unallocated[3];  /* requested minus made torque, normalized */
};

/* The gains from the PX4 parameters, per axis: P, I, D, FF, K and the integrator limit. */
void rate_control_gains_from_params(struct rate_control_gains *g, const double p[3],
                                    const double i[3], const double d[3], const double ff[3],
                                    const double k[3], const double int_lim[3],
                                    double d_cutoff_hz);

/* Empty integrator, no derivative history. */
void rate_control_reset(struct rate_control_state *s);

/* One step: measured body rate and its setpoint (rad/s, FRD), dt in s, the allocator's last
 * report, and whether the vehicle is landed (the integrator then holds). Writes the
 * normalized torque to torque[3]. */
void rate_control_update(const struct rate_control_gains *g, struct rate_control_state *s,
                         const double rate[3], const double rate_sp[3], double dt,
                         const struct rate_control_saturation *sat, int landed,
                         double torque[3]);

#endif
