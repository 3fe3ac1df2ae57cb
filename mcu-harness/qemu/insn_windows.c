/*
 * QEMU TCG plugin: exact guest instruction counts between two marker functions, and the
 * instruction mix (per mnemonic) inside those windows.
 *
 * Debian's QEMU 7.2 supports `-plugin` but ships none of the contrib plugins (no libinsn.so), so
 * scripts/target.sh builds this one. The declarations below are the few entry points of QEMU's
 * plugin API version 1 (QEMU 4.2 .. 8.x) that are used; they are written out here because
 * Debian ships no qemu-plugin.h.
 *
 * Arguments (-plugin ./insn_windows.so,begin=0x..,end=0x..,snap=0x..,out=FILE,mix=FILE):
 *   begin, end, snap  addresses of the guest's marker functions (`nm`, Thumb bit cleared)
 *   out               one line per window: instructions executed from entering the `begin`
 *                     marker to entering the `end` marker (a constant overhead of the marker
 *                     calls included; the guest measures it with an empty window)
 *   mix               on every entry of `snap`: the per-mnemonic counts of the instructions
 *                     executed inside windows since the previous snapshot, then "end"
 *
 * Counting is per translation block: a block's instructions are added when it starts. That is
 * exact as long as no block is left half way by an exception; the harness runs with no
 * interrupts enabled and never faults, and a semihosting BKPT ends its block.
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
typedef struct qemu_info_t qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void *userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
char *qemu_plugin_insn_disas(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

#define MAX_MNEMONICS 1024
#define MNEMONIC_LEN 24

/* One translated block: its instruction count and its mnemonics as (id, count) pairs. */
struct block {
    uint64_t n;
    size_t kinds;
    uint32_t id[];   /* kinds ids, then kinds counts, in one allocation */
};

static uint64_t marks[3]; /* begin, end, snap */
static FILE *out_f, *mix_f;
static uint64_t total, window_start;
static bool in_window;
static char mnemonic[MAX_MNEMONICS][MNEMONIC_LEN];
static size_t n_mnemonics;
static uint64_t hist[MAX_MNEMONICS];
static uint64_t windows;

static uint32_t intern(const char *disas)
{
    char m[MNEMONIC_LEN];
    size_t i = 0;
    while (disas[i] && disas[i] != ' ' && disas[i] != '\t' && i + 1 < MNEMONIC_LEN) {
        m[i] = disas[i];
        i++;
    }
    m[i] = 0;
    for (size_t k = 0; k < n_mnemonics; k++) {
        if (strcmp(mnemonic[k], m) == 0) {
            return (uint32_t)k;
        }
    }
    if (n_mnemonics == MAX_MNEMONICS) {
        return MAX_MNEMONICS - 1; /* the last slot collects any overflow */
    }
    strcpy(mnemonic[n_mnemonics], m);
    return (uint32_t)n_mnemonics++;
}

static void count(const struct block *b)
{
    if (in_window) {
        const uint32_t *cnt = b->id + b->kinds;
        for (size_t k = 0; k < b->kinds; k++) {
            hist[b->id[k]] += cnt[k];
        }
    }
    total += b->n;
}

static void on_block(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    count(ud);
}

static void on_begin(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    window_start = total;
    in_window = true;
    count(ud);
}

static void on_end(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    fprintf(out_f, "%" PRIu64 "\n", total - window_start);
    windows++;
    in_window = false;
    count(ud);
}

static void on_snap(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    if (mix_f) {
        for (size_t k = 0; k < n_mnemonics; k++) {
            if (hist[k]) {
                fprintf(mix_f, "%s %" PRIu64 "\n", mnemonic[k], hist[k]);
            }
        }
        fprintf(mix_f, "end\n");
        fflush(mix_f);
    }
    memset(hist, 0, sizeof hist);
    count(ud);
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    uint32_t ids[n ? n : 1], cnt[n ? n : 1];
    size_t kinds = 0;
    for (size_t i = 0; i < n; i++) {
        char *d = qemu_plugin_insn_disas(qemu_plugin_tb_get_insn(tb, i));
        uint32_t m = intern(d ? d : "?");
        free(d);
        size_t k = 0;
        while (k < kinds && ids[k] != m) {
            k++;
        }
        if (k == kinds) {
            ids[kinds] = m;
            cnt[kinds++] = 0;
        }
        cnt[k]++;
    }
    /* Blocks are never freed: QEMU may re-translate, and the guest image is small. */
    struct block *b = malloc(sizeof *b + 2 * kinds * sizeof(uint32_t));
    if (!b) {
        abort();
    }
    b->n = n;
    b->kinds = kinds;
    memcpy(b->id, ids, kinds * sizeof(uint32_t));
    memcpy(b->id + kinds, cnt, kinds * sizeof(uint32_t));
    uint64_t pc = qemu_plugin_tb_vaddr(tb);
    qemu_plugin_vcpu_udata_cb_t cb = pc == marks[0]   ? on_begin
                                     : pc == marks[1] ? on_end
                                     : pc == marks[2] ? on_snap
                                                      : on_block;
    qemu_plugin_register_vcpu_tb_exec_cb(tb, cb, QEMU_PLUGIN_CB_NO_REGS, b);
}

static void at_exit(qemu_plugin_id_t id, void *ud)
{
    (void)id;
    (void)ud;
    char line[160];
    snprintf(line, sizeof line, "insn_windows: %" PRIu64 " windows, %" PRIu64 " instructions in all\n",
             windows, total);
    qemu_plugin_outs(line);
    fclose(out_f);
    if (mix_f) {
        fclose(mix_f);
    }
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id,
                                                               const qemu_info_t *info, int argc,
                                                               char **argv)
{
    (void)info;
    const char *out = NULL, *mix = NULL;
    static const char *const names[3] = {"begin=", "end=", "snap="};
    for (int i = 0; i < argc; i++) {
        for (int k = 0; k < 3; k++) {
            size_t l = strlen(names[k]);
            if (strncmp(argv[i], names[k], l) == 0) {
                marks[k] = strtoull(argv[i] + l, NULL, 0) & ~1ull; /* Thumb bit */
            }
        }
        if (strncmp(argv[i], "out=", 4) == 0) {
            out = argv[i] + 4;
        } else if (strncmp(argv[i], "mix=", 4) == 0) {
            mix = argv[i] + 4;
        }
    }
    if (!marks[0] || !marks[1] || !out) {
        fprintf(stderr, "insn_windows: need begin=ADDR,end=ADDR,out=FILE (snap=ADDR,mix=FILE optional)\n");
        return -1;
    }
    out_f = fopen(out, "w");
    if (!out_f) {
        perror(out);
        return -1;
    }
    if (mix) {
        mix_f = fopen(mix, "w");
        if (!mix_f) {
            perror(mix);
            return -1;
        }
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
