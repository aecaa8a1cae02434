/* The body-rate controller; the equations and their order are README.md's. */
#include "rate_control.h"

#include <math.h>

#define RC_PI 3.14159265358979323846
/* The I gain fades with the square of the rate error over 400 deg/s (PX4's RateControl). */
#define I_FADE_RADPS (400.0 * RC_PI / 180.0)

void rate_control_gains_from_params(struct rate_control_gains *g, const double p[3],
                                    const double i[3], const double d[3], const double ff[3],
                                    const double k[3], const double int_lim[3],
                                    double d_cutoff_hz)
{
    for (int a = 0; a < 3; a++) {
        g->p[a] = k[a] * p[a];
        g->i[a] = k[a] * i[a];
        g->d[a] = k[a] * d[a];
        g->ff[a] = ff[a];
        g->int_lim[a] = int_lim[a];
    }
    g->d_cutoff_hz = d_cutoff_hz;
}

void rate_control_reset(struct rate_control_state *s)
{
    for (int a = 0; a < 3; a++) {
        s->integral[a] = 0.0;
        s->rate_prev[a] = 0.0;
        s->rate_dot[a] = 0.0;
    }
    s->has_prev = 0;
}

/* (2): the backward difference through a first-order low-pass. A non-finite sample restarts
 * the difference and a non-positive or non-finite dt holds the output. */
static void filtered_derivative(struct rate_control_state *s, const double rate[3], double dt,
                                double cutoff_hz)
{
    for (int a = 0; a < 3; a++) {
        if (!isfinite(rate[a])) {
            s->has_prev = 0;
            return;
        }
    }
    if (!(isfinite(dt) && dt > 0.0)) {
        return;
    }
    if (s->has_prev) {
        double alpha = 1.0;
        if (isfinite(cutoff_hz) && cutoff_hz > 0.0) {
            alpha = dt / (dt + 1.0 / (2.0 * RC_PI * cutoff_hz));
        }
        for (int a = 0; a < 3; a++) {
            double raw = (rate[a] - s->rate_prev[a]) / dt;
            s->rate_dot[a] = s->rate_dot[a] + (raw - s->rate_dot[a]) * alpha;
        }
    }
    for (int a = 0; a < 3; a++) {
        s->rate_prev[a] = rate[a];
    }
    s->has_prev = 1;
}

/* (4)-(7): conditional integration, back-calculation, I-term fade, clamp. */
static void integrate(const struct rate_control_gains *g, struct rate_control_state *s,
                      const double error[3], double dt,
                      const struct rate_control_saturation *sat)
{
    for (int a = 0; a < 3; a++) {
        double e = error[a];
        if (g->p[a] > 0.0 && isfinite(sat->unallocated[a])) {
            e -= sat->unallocated[a] / g->p[a];
        }
        if (sat->positive[a]) {
            e = fmin(e, 0.0);
        }
        if (sat->negative[a]) {
            e = fmax(e, 0.0);
        }
        double q = error[a] / I_FADE_RADPS;
        double fade = q * q;
        double next = s->integral[a] + fmax(1.0 - fade, 0.0) * g->i[a] * e * dt;
        if (isfinite(next)) {
            double lim = g->int_lim[a];
            if (next < -lim) {
                next = -lim;
            }
            if (next > lim) {
                next = lim;
            }
            s->integral[a] = next;
        }
    }
}

void rate_control_update(const struct rate_control_gains *g, struct rate_control_state *s,
                         const double rate[3], const double rate_sp[3], double dt,
                         const struct rate_control_saturation *sat, int landed,
                         double torque[3])
{
    double error[3];
    filtered_derivative(s, rate, dt, g->d_cutoff_hz);
    for (int a = 0; a < 3; a++) {
        error[a] = rate_sp[a] - rate[a];
        /* (3): the integrator as it was before this step. */
        torque[a] = g->p[a] * error[a] + s->integral[a] - g->d[a] * s->rate_dot[a]
                    + g->ff[a] * rate_sp[a];
    }
    if (!landed && isfinite(dt) && dt > 0.0) {
        integrate(g, s, error, dt, sat);
    }
    for (int a = 0; a < 3; a++) {
        if (!isfinite(torque[a])) {
            torque[a] = 0.0;
        }
    }
}
