/*
 * The paper's protocol (Table I, Q-learning; Table II, accelerated Q-learning)
 * for one map and many seeds, as a plain C99 loop on one core.
 *
 * Two uses (benchmarks/c_reference.py builds and runs it):
 *   - the stand-in for the speed limit of aql's compiled loop (benchmarks/speed.py);
 *   - an independent implementation of the same loop: seeded with the exact
 *     PCG64 state of aql's training generator, it gives the very same
 *     records, bit for bit (tests/test_c_reference.py).
 *
 * Only METHOD.md's default readings: a deterministic world (slip 0); a fail
 * state ends the episode (#3); QN is not updated on a move into a fail state
 * (#4); QF at the current tau (#5); a pair blamed again gets the new pF (#6);
 * pF never fades (#7); l+1 blamed pairs, m-l..m (#8); no training step limit
 * but max_steps, which truncates without blame (#9); the greedy run follows
 * argmax QT, ties to the lowest action (#10), and a run entering a fail
 * state, looping or reaching the cap is recorded as the cap (#11); k = first_k
 * in the first episode (#14); QN = q_init (#15); the max of eq. (1) over the
 * actions valid in s' (#16). The greedy runs draw no random numbers then.
 *
 * The floating-point operations are those of aql.learners, in the same
 * order, so that every record is the same double.
 *
 * Usage: protocol OUTPUT < INPUT
 *
 * INPUT (text, written by benchmarks/c_reference.py; reals as C99 hex floats):
 *     accelerated 0|1
 *     episodes E
 *     alpha X / gamma X / tau_max X / tau_min X / first_k K / c C
 *     p_min X / p_max X / q_init X / max_steps N / greedy_cap N
 *     map HEIGHT WIDTH
 *     HEIGHT rows of the map, top row first (. S G F, aql's map format)
 *     runs R
 *     R lines: SEED STATE INC  (the PCG64 state and increment, 32 hex digits each)
 * OUTPUT (binary, native byte order), per run in input order:
 *     int64 train_steps[E], int64 greedy_steps[E],
 *     double q_normal[n_states * 4], double p_fail[n_states * 4]
 * stdout, three lines: "seconds S cpu_seconds C runs R training_steps T", S
 * the wall time and C the CPU time of the runs alone (reading the input and
 * writing the output excluded); "run_seconds S1 S2 ...", the wall time of
 * each run; "run_cpu_seconds C1 C2 ...", the CPU time of each run.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime, CLOCK_PROCESS_CPUTIME_ID */

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ------------------------------------------------------------------------ */
/* numpy's PCG64: a 128-bit LCG with the XSL-RR output (O'Neill's pcg64).   */

#define PCG_MULTIPLIER_HIGH 2549297995355413924ULL
#define PCG_MULTIPLIER_LOW 4865540595714422341ULL

#if defined(__SIZEOF_INT128__) && !defined(PCG_EMULATED_128BIT)
/* GCC and Clang: 128-bit integers, as numpy uses them */
typedef unsigned __int128 uint128;

static uint128 make128(uint64_t high, uint64_t low) { return ((uint128)high << 64) | low; }
static uint64_t high64(uint128 x) { return (uint64_t)(x >> 64); }
static uint64_t low64(uint128 x) { return (uint64_t)x; }
static uint128 lcg_step(uint128 state, uint128 increment)
{
    return state * make128(PCG_MULTIPLIER_HIGH, PCG_MULTIPLIER_LOW) + increment;
}
#else /* any other C99 compiler (or -DPCG_EMULATED_128BIT): the same arithmetic on 64-bit halves */
typedef struct { uint64_t high, low; } uint128;

static uint128 make128(uint64_t high, uint64_t low) { uint128 x = {high, low}; return x; }
static uint64_t high64(uint128 x) { return x.high; }
static uint64_t low64(uint128 x) { return x.low; }
static uint128 multiply_64x64(uint64_t a, uint64_t b) /* the full 128-bit product */
{
    uint64_t a_lo = a & 0xffffffffu, a_hi = a >> 32, b_lo = b & 0xffffffffu, b_hi = b >> 32;
    uint64_t lo_lo = a_lo * b_lo, hi_lo = a_hi * b_lo, lo_hi = a_lo * b_hi, hi_hi = a_hi * b_hi;
    uint64_t cross = (lo_lo >> 32) + (hi_lo & 0xffffffffu) + lo_hi;
    return make128(hi_hi + (hi_lo >> 32) + (cross >> 32), (cross << 32) | (lo_lo & 0xffffffffu));
}
static uint128 lcg_step(uint128 state, uint128 increment)
{
    uint128 product = multiply_64x64(state.low, PCG_MULTIPLIER_LOW);
    uint64_t high = product.high + state.low * PCG_MULTIPLIER_HIGH + state.high * PCG_MULTIPLIER_LOW;
    uint64_t low = product.low + increment.low;
    high += increment.high + (low < product.low);
    return make128(high, low);
}
#endif

typedef struct {
    uint128 state, increment;
} Pcg64;

static uint64_t pcg64_next64(Pcg64 *rng)
{
    uint64_t xored;
    unsigned rotation;
    rng->state = lcg_step(rng->state, rng->increment);
    xored = high64(rng->state) ^ low64(rng->state);
    rotation = (unsigned)(high64(rng->state) >> 58);
    return (xored >> rotation) | (xored << ((64u - rotation) & 63u));
}

/* numpy's Generator.random(): the top 53 bits of the next 64, in [0, 1). */
static double pcg64_random(Pcg64 *rng)
{
    return (double)(pcg64_next64(rng) >> 11) * (1.0 / 9007199254740992.0);
}

/* ------------------------------------------------------------------------ */
/* The grid world of Section IV-A (aql.world.grid, aql.world.transitions).  */

enum { EAST, WEST, SOUTH, NORTH, N_ACTIONS };              /* actions 1..4 of the paper */
static const int MOVE_ROW[N_ACTIONS] = {0, 0, -1, 1};       /* rows counted from the bottom */
static const int MOVE_COL[N_ACTIONS] = {1, -1, 0, 0};
enum { PLAIN, INTO_GOAL, INTO_FAIL };                       /* the kind of a transition */
#define REWARD_GOAL 100.0
#define REWARD_FAIL -100.0

typedef struct {
    int n_states, start;
    int *next_state;      /* [s * N_ACTIONS + a]; an invalid action stays in s */
    double *reward;       /* [s * N_ACTIONS + a] */
    unsigned char *kind;  /* [s * N_ACTIONS + a]: PLAIN, INTO_GOAL, INTO_FAIL */
    unsigned char *valid; /* [s * N_ACTIONS + a]: the move stays on the grid */
} World;

typedef struct {
    int accelerated, episodes, first_k, c, max_steps, greedy_cap;
    double alpha, gamma, tau_max, tau_min, p_min, p_max, q_init;
} Settings;

static void fail_input(const char *what)
{
    fprintf(stderr, "protocol: bad input: %s\n", what);
    exit(2);
}

static void *allocate(size_t count, size_t size)
{
    void *memory = calloc(count, size);
    if (memory == NULL) {
        fprintf(stderr, "protocol: out of memory\n");
        exit(1);
    }
    return memory;
}

/* The world of a map given top row first, numbered as the paper does: state
 * row * width + col with row 0 the bottom row. */
static World build_world(int height, int width, char **rows_top_first)
{
    World world;
    int n = height * width, s, a, start_count = 0;
    world.n_states = n;
    world.start = -1;
    world.next_state = allocate((size_t)n * N_ACTIONS, sizeof(int));
    world.reward = allocate((size_t)n * N_ACTIONS, sizeof(double));
    world.kind = allocate((size_t)n * N_ACTIONS, 1);
    world.valid = allocate((size_t)n * N_ACTIONS, 1);
    for (s = 0; s < n; s++) {
        int row = s / width, col = s % width;
        if (rows_top_first[height - 1 - row][col] == 'S') {
            world.start = s;
            start_count++;
        }
        for (a = 0; a < N_ACTIONS; a++) {
            int r = row + MOVE_ROW[a], k = col + MOVE_COL[a], i = s * N_ACTIONS + a;
            int inside = r >= 0 && r < height && k >= 0 && k < width;
            char entered = inside ? rows_top_first[height - 1 - r][k] : '.';
            world.valid[i] = (unsigned char)inside;
            world.next_state[i] = inside ? r * width + k : s;
            world.kind[i] = entered == 'G' ? INTO_GOAL : entered == 'F' ? INTO_FAIL : PLAIN;
            world.reward[i] = entered == 'G' ? REWARD_GOAL : entered == 'F' ? REWARD_FAIL : 0.0;
        }
    }
    if (start_count != 1)
        fail_input("the map needs exactly one start cell S");
    return world;
}

/* ------------------------------------------------------------------------ */
/* The equations (aql.learners.equations).                                  */

/* Eq. (6): tau = tau_max - k at episode k, never below tau_min. */
static double temperature(int k, const Settings *st)
{
    double tau = st->tau_max - (double)k;
    return tau > st->tau_min ? tau : st->tau_min;
}

/* Eq. (2): QF = tau * ln(1 - pF), exactly 0 when pF = 0. */
static double q_fail(double p_fail, double tau)
{
    return p_fail == 0.0 ? 0.0 : tau * log1p(-p_fail);
}

/* Eq. (4): how far back to blame, from the trace length m and the constant c. */
static int trace_length(int m, int c)
{
    if (m > 2 * c)
        return 2 * c;
    if (m > c + 1)
        return c + 1;
    return c - 1 < m - 1 ? c - 1 : m - 1;
}

/* Eq. (5): pF of the i-th pair (1-based) of the trace, pmin at i = m - l up to pmax at i = m. */
static double failure_probability(int i, int m, int l, double p_min, double p_max)
{
    if (l == 0 || i == m)
        return p_max;
    return p_min * exp(log(p_max / p_min) * (double)(i - (m - l)) / (double)l);
}

/* Eq. (1): Q(s,a) + alpha * (r + gamma * max_a' Q(s',a') - Q(s,a)). */
static double q_learning_update(double q_sa, double reward, double q_next_max, const Settings *st)
{
    double target = reward + st->gamma * q_next_max;
    return q_sa + st->alpha * (target - q_sa);
}

/* max_a' QN(s', a') over the actions valid in s' (METHOD.md #16). */
static double max_next_value(const double *q_normal, const unsigned char *valid, int s_next)
{
    double best = -INFINITY;
    int a;
    for (a = 0; a < N_ACTIONS; a++)
        if (valid[s_next * N_ACTIONS + a] && q_normal[s_next * N_ACTIONS + a] > best)
            best = q_normal[s_next * N_ACTIONS + a];
    return best;
}

/* Eq. (3) and the draw: QT = QN + QF, p(s,a) proportional to exp((QT - max QT) / tau)
 * over the valid actions, normalised by 1/total; the valid action whose cumulative
 * probability first exceeds u. */
static int choose_action(const double *q_normal, const double *q_fail_table,
                         const unsigned char *valid, int s, double tau, double u)
{
    double q_total[N_ACTIONS], probability[N_ACTIONS];
    double q_max = -INFINITY, total = 0.0, scale, cumulative = 0.0;
    int a, last_valid = -1;
    for (a = 0; a < N_ACTIONS; a++)
        q_total[a] = q_normal[s * N_ACTIONS + a] + q_fail_table[s * N_ACTIONS + a];
    for (a = 0; a < N_ACTIONS; a++)
        if (valid[s * N_ACTIONS + a] && q_total[a] > q_max)
            q_max = q_total[a];
    for (a = 0; a < N_ACTIONS; a++) {
        if (valid[s * N_ACTIONS + a]) {
            double gap = q_total[a] - q_max;
            probability[a] = gap == 0.0 ? 1.0 : exp(gap / tau);
            total += probability[a];
        } else {
            probability[a] = 0.0;
        }
    }
    scale = 1.0 / total;
    for (a = 0; a < N_ACTIONS; a++)
        probability[a] *= scale;
    for (a = 0; a < N_ACTIONS; a++) {
        if (valid[s * N_ACTIONS + a]) {
            cumulative += probability[a];
            last_valid = a;
            if (u < cumulative)
                return a;
        }
    }
    return last_valid; /* u within rounding of 1 */
}

/* ------------------------------------------------------------------------ */
/* The protocol (aql.learners.protocol.run_protocol).                       */

typedef struct {
    double *q_normal, *p_fail, *q_fail_table;
    double *log_survival;          /* ln(1 - pF), to follow tau in eq. (2) */
    int *trace_states, *trace_actions; /* a ring of the last 2c + 1 pairs */
    int *stamp;                    /* greedy run: the run that last visited each state */
} Tables;

/* Table II, fail branch: l by (4), pF of pairs m - l .. m by (5), QF by (2).
 * Pair i (1-based) of the episode sits at (i - 1) % ring. */
static void blame_trace(Tables *t, int m, double tau, const Settings *st)
{
    int ring = 2 * st->c + 1, l = trace_length(m, st->c), i;
    for (i = m - l; i <= m; i++) {
        double p = failure_probability(i, m, l, st->p_min, st->p_max);
        int pair = t->trace_states[(i - 1) % ring] * N_ACTIONS + t->trace_actions[(i - 1) % ring];
        t->p_fail[pair] = p;
        t->q_fail_table[pair] = q_fail(p, tau);
        t->log_survival[pair] = log1p(-p);
    }
}

/* The greedy run from S (Section IV-B): argmax QT, ties to the lowest action.
 * Returns its length if it reaches a goal, else greedy_cap (a fail state, a
 * revisited state, which in this deterministic world means a loop, or the cap). */
static int greedy_run(const World *w, const Tables *t, int stamp_id, const Settings *st)
{
    int s = w->start, steps = 0;
    while (steps < st->greedy_cap) {
        int a, best = -1, pair;
        double best_value = -INFINITY;
        if (t->stamp[s] == stamp_id)
            return st->greedy_cap; /* a loop */
        t->stamp[s] = stamp_id;
        for (a = 0; a < N_ACTIONS; a++) {
            int i = s * N_ACTIONS + a;
            double value = t->q_normal[i] + t->q_fail_table[i];
            if (w->valid[i] && (best < 0 || value > best_value)) {
                best = a;
                best_value = value;
            }
        }
        pair = s * N_ACTIONS + best;
        s = w->next_state[pair];
        steps++;
        if (w->kind[pair] == INTO_GOAL)
            return steps;
        if (w->kind[pair] == INTO_FAIL)
            return st->greedy_cap;
    }
    return st->greedy_cap;
}

/* One seed: episodes of Table I (or II), each followed by a greedy run. */
static long run_protocol(const World *w, const Settings *st, Pcg64 *rng, Tables *t,
                         int64_t *train_steps, int64_t *greedy_steps)
{
    int n_pairs = w->n_states * N_ACTIONS, ring = 2 * st->c + 1, i, episode;
    long all_steps = 0;
    double tau = temperature(st->first_k, st);
    for (i = 0; i < n_pairs; i++) {
        t->q_normal[i] = st->q_init;
        t->p_fail[i] = t->q_fail_table[i] = t->log_survival[i] = 0.0;
    }
    for (i = 0; i < w->n_states; i++)
        t->stamp[i] = 0;

    for (episode = 1; episode <= st->episodes; episode++) {
        double tau_before = tau;
        int s = w->start, m = 0, position = -1, steps = 0;
        tau = temperature(episode - 1 + st->first_k, st); /* eq. (6) */
        if (tau != tau_before)
            for (i = 0; i < n_pairs; i++)
                t->q_fail_table[i] = t->log_survival[i] * tau; /* eq. (2) at the new tau */
        for (;;) { /* repeat (for each step) */
            /* choose an action, a, at s using the policy given in (3) */
            int a = choose_action(t->q_normal, t->q_fail_table, w->valid, s, tau,
                                  pcg64_random(rng));
            /* take the action, a, and observe a reward, r, and a next state, s' */
            int pair = s * N_ACTIONS + a, s_next = w->next_state[pair];
            int fail = w->kind[pair] == INTO_FAIL, goal = w->kind[pair] == INTO_GOAL;
            steps++;
            m++;
            position = position + 1 < ring ? position + 1 : 0; /* (m - 1) % ring */
            t->trace_states[position] = s;
            t->trace_actions[position] = a;
            if (st->accelerated && fail) {
                blame_trace(t, m, tau, st); /* l by (4), pF by (5), QF by (2) */
            } else { /* eq. (1); the bootstrap term is 0 at a terminal next state */
                double q_next = goal || fail ? 0.0 : max_next_value(t->q_normal, w->valid, s_next);
                t->q_normal[pair] = q_learning_update(t->q_normal[pair], w->reward[pair], q_next, st);
            }
            s = s_next; /* s <- s' */
            if (goal || fail || steps >= st->max_steps) /* until s is terminal (or truncated) */
                break;
        }
        train_steps[episode - 1] = steps;
        greedy_steps[episode - 1] = greedy_run(w, t, episode, st);
        all_steps += steps;
    }
    return all_steps;
}

/* ------------------------------------------------------------------------ */
/* Input, output, timing.                                                   */

static double read_real(const char *name)
{
    char key[64], text[128];
    if (scanf("%63s %127s", key, text) != 2 || strcmp(key, name) != 0)
        fail_input(name);
    return strtod(text, NULL);
}

static int read_int(const char *name)
{
    char key[64];
    int value;
    if (scanf("%63s %d", key, &value) != 2 || strcmp(key, name) != 0)
        fail_input(name);
    return value;
}

static uint128 parse_hex128(const char *text)
{
    uint64_t high = 0, low = 0;
    size_t length = strlen(text), k;
    if (length != 32)
        fail_input("a PCG64 state or increment must be 32 hex digits");
    for (k = 0; k < 32; k++) {
        char ch = text[k];
        uint64_t digit = ch >= '0' && ch <= '9' ? (uint64_t)(ch - '0')
                       : ch >= 'a' && ch <= 'f' ? (uint64_t)(ch - 'a' + 10)
                       : 16;
        if (digit == 16)
            fail_input("a PCG64 state or increment must be lowercase hex");
        if (k < 16)
            high = high << 4 | digit;
        else
            low = low << 4 | digit;
    }
    return make128(high, low);
}

static double seconds_now(clockid_t clock) /* CLOCK_MONOTONIC: wall; CLOCK_PROCESS_CPUTIME_ID */
{
    struct timespec now;
    clock_gettime(clock, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

int main(int argc, char **argv)
{
    Settings st;
    World world;
    Tables tables;
    Pcg64 *rngs;
    int64_t *train_steps, *greedy_steps;
    double *q_normal_out, *p_fail_out, *run_seconds, *run_cpu_seconds;
    double started, cpu_started, seconds, cpu_seconds;
    int height, width, row, n_runs, run, n_pairs;
    long total_steps = 0;
    char **rows;
    FILE *out;

    if (argc != 2) {
        fprintf(stderr, "usage: protocol OUTPUT < INPUT\n");
        return 2;
    }
    st.accelerated = read_int("accelerated");
    st.episodes = read_int("episodes");
    st.alpha = read_real("alpha");
    st.gamma = read_real("gamma");
    st.tau_max = read_real("tau_max");
    st.tau_min = read_real("tau_min");
    st.first_k = read_int("first_k");
    st.c = read_int("c");
    st.p_min = read_real("p_min");
    st.p_max = read_real("p_max");
    st.q_init = read_real("q_init");
    st.max_steps = read_int("max_steps");
    st.greedy_cap = read_int("greedy_cap");
    if (st.episodes < 1 || st.c < 1 || st.max_steps < 1 || st.greedy_cap < 1)
        fail_input("episodes, c, max_steps and greedy_cap must be >= 1");

    {
        char key[64];
        if (scanf("%63s %d %d", key, &height, &width) != 3 || strcmp(key, "map") != 0
            || height < 1 || width < 1)
            fail_input("map HEIGHT WIDTH");
    }
    rows = allocate((size_t)height, sizeof(char *));
    for (row = 0; row < height; row++) {
        rows[row] = allocate((size_t)width + 1, 1);
        {
            char format[32];
            sprintf(format, "%%%ds", width);
            if (scanf(format, rows[row]) != 1 || (int)strlen(rows[row]) != width)
                fail_input("a map row");
        }
    }
    world = build_world(height, width, rows);
    n_pairs = world.n_states * N_ACTIONS;

    n_runs = read_int("runs");
    if (n_runs < 1)
        fail_input("runs must be >= 1");
    rngs = allocate((size_t)n_runs, sizeof(Pcg64));
    for (run = 0; run < n_runs; run++) {
        long seed;
        char state[64], increment[64];
        if (scanf("%ld %63s %63s", &seed, state, increment) != 3)
            fail_input("a run: SEED STATE INC");
        rngs[run].state = parse_hex128(state);
        rngs[run].increment = parse_hex128(increment);
    }

    tables.q_normal = allocate((size_t)n_pairs, sizeof(double));
    tables.p_fail = allocate((size_t)n_pairs, sizeof(double));
    tables.q_fail_table = allocate((size_t)n_pairs, sizeof(double));
    tables.log_survival = allocate((size_t)n_pairs, sizeof(double));
    tables.trace_states = allocate((size_t)(2 * st.c + 1), sizeof(int));
    tables.trace_actions = allocate((size_t)(2 * st.c + 1), sizeof(int));
    tables.stamp = allocate((size_t)world.n_states, sizeof(int));
    train_steps = allocate((size_t)n_runs * st.episodes, sizeof(int64_t));
    greedy_steps = allocate((size_t)n_runs * st.episodes, sizeof(int64_t));
    q_normal_out = allocate((size_t)n_runs * n_pairs, sizeof(double));
    p_fail_out = allocate((size_t)n_runs * n_pairs, sizeof(double));
    run_seconds = allocate((size_t)n_runs, sizeof(double));
    run_cpu_seconds = allocate((size_t)n_runs, sizeof(double));

    started = seconds_now(CLOCK_MONOTONIC);
    cpu_started = seconds_now(CLOCK_PROCESS_CPUTIME_ID);
    for (run = 0; run < n_runs; run++) {
        double run_started = seconds_now(CLOCK_MONOTONIC);
        double run_cpu_started = seconds_now(CLOCK_PROCESS_CPUTIME_ID);
        total_steps += run_protocol(&world, &st, &rngs[run], &tables,
                                    train_steps + (size_t)run * st.episodes,
                                    greedy_steps + (size_t)run * st.episodes);
        memcpy(q_normal_out + (size_t)run * n_pairs, tables.q_normal, sizeof(double) * n_pairs);
        memcpy(p_fail_out + (size_t)run * n_pairs, tables.p_fail, sizeof(double) * n_pairs);
        run_cpu_seconds[run] = seconds_now(CLOCK_PROCESS_CPUTIME_ID) - run_cpu_started;
        run_seconds[run] = seconds_now(CLOCK_MONOTONIC) - run_started;
    }
    cpu_seconds = seconds_now(CLOCK_PROCESS_CPUTIME_ID) - cpu_started;
    seconds = seconds_now(CLOCK_MONOTONIC) - started;

    out = fopen(argv[1], "wb");
    if (out == NULL) {
        fprintf(stderr, "protocol: cannot write %s\n", argv[1]);
        return 1;
    }
    for (run = 0; run < n_runs; run++) {
        fwrite(train_steps + (size_t)run * st.episodes, sizeof(int64_t), st.episodes, out);
        fwrite(greedy_steps + (size_t)run * st.episodes, sizeof(int64_t), st.episodes, out);
        fwrite(q_normal_out + (size_t)run * n_pairs, sizeof(double), n_pairs, out);
        fwrite(p_fail_out + (size_t)run * n_pairs, sizeof(double), n_pairs, out);
    }
    if (fclose(out) != 0) {
        fprintf(stderr, "protocol: cannot write %s\n", argv[1]);
        return 1;
    }
    printf("seconds %.9f cpu_seconds %.9f runs %d training_steps %ld\nrun_seconds", seconds,
           cpu_seconds, n_runs, total_steps);
    for (run = 0; run < n_runs; run++)
        printf(" %.9f", run_seconds[run]);
    printf("\nrun_cpu_seconds");
    for (run = 0; run < n_runs; run++)
        printf(" %.9f", run_cpu_seconds[run]);
    printf("\n");
    return 0;
}
