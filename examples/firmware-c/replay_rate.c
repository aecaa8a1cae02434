/*
 * Feeds quadsitl's rate-loop vectors through rate_control.c: reads the gains from the
 * header's "parameters", then each step of rate.csv (inputs by column name), and prints one
 * line per step: torque x y z, integrator x y z, rate derivative x y z, each %.17g.
 *
 *   replay_rate vectors.json rate.csv
 *
 * Exit 0 done, 2 a file that cannot be read or lacks what is needed (one line on stderr).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rate_control.h"

#define MAX_LINE 65536
#define MAX_COLUMNS 128

static void fail(const char *what, const char *why)
{
    fprintf(stderr, "replay_rate: %s: %s\n", what, why);
    exit(2);
}

static char *read_all(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fail(path, "cannot be opened");
    }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *text = malloc((size_t)n + 1);
    if (!text || fread(text, 1, (size_t)n, f) != (size_t)n) {
        fail(path, "cannot be read");
    }
    text[n] = '\0';
    fclose(f);
    return text;
}

/* The number after "name": inside the header's "parameters" object. */
static double parameter(const char *params, const char *name)
{
    char key[64];
    snprintf(key, sizeof key, "\"%s\":", name);
    const char *at = strstr(params, key);
    if (!at) {
        fail(name, "not in the header's parameters");
    }
    char *end;
    double v = strtod(at + strlen(key), &end);
    if (end == at + strlen(key)) {
        fail(name, "is not a number");
    }
    return v;
}

static void axes(const char *params, const char *const names[3], double out[3])
{
    for (int a = 0; a < 3; a++) {
        out[a] = parameter(params, names[a]);
    }
}

static void gains_from_header(const char *path, struct rate_control_gains *g)
{
    char *json = read_all(path);
    char *params = strstr(json, "\"parameters\"");
    if (!params) {
        fail(path, "has no \"parameters\"");
    }
    char *close = strchr(params, '}');
    if (!close) {
        fail(path, "\"parameters\" is not closed");
    }
    *close = '\0'; /* search this object only: "parameter_units" repeats the names */
    static const char *const p[3] = {"MC_ROLLRATE_P", "MC_PITCHRATE_P", "MC_YAWRATE_P"};
    static const char *const i[3] = {"MC_ROLLRATE_I", "MC_PITCHRATE_I", "MC_YAWRATE_I"};
    static const char *const d[3] = {"MC_ROLLRATE_D", "MC_PITCHRATE_D", "MC_YAWRATE_D"};
    static const char *const ff[3] = {"MC_ROLLRATE_FF", "MC_PITCHRATE_FF", "MC_YAWRATE_FF"};
    static const char *const k[3] = {"MC_ROLLRATE_K", "MC_PITCHRATE_K", "MC_YAWRATE_K"};
    static const char *const lim[3] = {"MC_RR_INT_LIM", "MC_PR_INT_LIM", "MC_YR_INT_LIM"};
    double vp[3], vi[3], vd[3], vff[3], vk[3], vlim[3];
    axes(params, p, vp);
    axes(params, i, vi);
    axes(params, d, vd);
    axes(params, ff, vff);
    axes(params, k, vk);
    axes(params, lim, vlim);
    rate_control_gains_from_params(g, vp, vi, vd, vff, vk, vlim,
                                   parameter(params, "MC_DTERM_CUTOFF"));
    free(json);
}

/* Column indices of the inputs, by name, from the CSV's first line. */
enum { DT, GYRO = DT + 1, SP = GYRO + 3, SAT_POS = SP + 3, SAT_NEG = SAT_POS + 3,
       UNALLOC = SAT_NEG + 3, INPUTS = UNALLOC + 3 };

static void input_columns(char *header, int index[INPUTS])
{
    static const char *const names[INPUTS] = {
        "dt_s",
        "gyro_x_radps", "gyro_y_radps", "gyro_z_radps",
        "rate_sp_x_radps", "rate_sp_y_radps", "rate_sp_z_radps",
        "sat_pos_x", "sat_pos_y", "sat_pos_z",
        "sat_neg_x", "sat_neg_y", "sat_neg_z",
        "unallocated_x_norm", "unallocated_y_norm", "unallocated_z_norm",
    };
    for (int n = 0; n < INPUTS; n++) {
        index[n] = -1;
    }
    header[strcspn(header, "\r\n")] = '\0';
    int col = 0;
    for (char *name = strtok(header, ","); name; name = strtok(NULL, ","), col++) {
        for (int n = 0; n < INPUTS; n++) {
            if (strcmp(name, names[n]) == 0) {
                index[n] = col;
            }
        }
    }
    for (int n = 0; n < INPUTS; n++) {
        if (index[n] < 0) {
            fail(names[n], "is not a column of the CSV");
        }
    }
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fail("usage", "replay_rate vectors.json rate.csv");
    }
    struct rate_control_gains g;
    gains_from_header(argv[1], &g);
    FILE *csv = fopen(argv[2], "r");
    if (!csv) {
        fail(argv[2], "cannot be opened");
    }
    static char line[MAX_LINE];
    if (!fgets(line, sizeof line, csv)) {
        fail(argv[2], "is empty");
    }
    int index[INPUTS];
    input_columns(line, index);

    struct rate_control_state s;
    rate_control_reset(&s);
    while (fgets(line, sizeof line, csv)) {
        double v[MAX_COLUMNS];
        int n = 0;
        char *at = line;
        while (n < MAX_COLUMNS) {
            char *end;
            v[n++] = strtod(at, &end);
            if (end == at) {
                fail(argv[2], "a value is not a number");
            }
            if (*end != ',') {
                break;
            }
            at = end + 1;
        }
        for (int c = 0; c < INPUTS; c++) {
            if (index[c] >= n) {
                fail(argv[2], "a row is shorter than its header");
            }
        }
        struct rate_control_saturation sat;
        double rate[3], sp[3], torque[3];
        for (int a = 0; a < 3; a++) {
            rate[a] = v[index[GYRO + a]];
            sp[a] = v[index[SP + a]];
            sat.positive[a] = v[index[SAT_POS + a]] != 0.0;
            sat.negative[a] = v[index[SAT_NEG + a]] != 0.0;
            sat.unallocated[a] = v[index[UNALLOC + a]];
        }
        /* quadsitl's flight core runs the rate loop airborne: landed is false. */
        rate_control_update(&g, &s, rate, sp, v[index[DT]], &sat, 0, torque);
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", torque[0], torque[1],
               torque[2], s.integral[0], s.integral[1], s.integral[2], s.rate_dot[0],
               s.rate_dot[1], s.rate_dot[2]);
    }
    fclose(csv);
    return 0;
}
