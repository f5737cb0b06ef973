/* qemu_insn_count: TCG plugin for qemu-user 7.2 that counts executed guest instructions.
 *
 * Debian's qemu-user is built with plugin support but ships neither the contrib plugins nor
 * <qemu/qemu-plugin.h>, so the few entry points used here are declared by hand; they are the
 * stable C API of plugin API version 1 (QEMU 5.2 to 7.2), which qemu checks at load time
 * through qemu_plugin_version. Each translated block gets an inline "add n_insns to the
 * counter" op: no callback per instruction, so the guest runs at near normal qemu speed.
 *
 * Usage: qemu-arm -plugin libqemu_insn_count.so,out=FILE prog ...   (writes the count to FILE)
 * Single-threaded guests only (one counter; bench_daemon --ticks-only runs no thread). */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_info_t;
struct qemu_plugin_tb;
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb* tb, enum qemu_plugin_op op, void* ptr,
                                              uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static uint64_t insn_count;
static char out_path[4096];

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &insn_count, qemu_plugin_tb_n_insns(tb));
}

static void on_guest_exit(qemu_plugin_id_t id, void* userdata) {
  (void)id;
  (void)userdata;
  FILE* f = fopen(out_path, "w");
  if (f == NULL) {
    fprintf(stderr, "qemu_insn_count: cannot write %s\n", out_path);
    return;
  }
  fprintf(f, "%llu\n", (unsigned long long)insn_count);
  fclose(f);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const struct qemu_info_t* info,
                                                               int argc, char** argv) {
  (void)info;
  for (int i = 0; i < argc; ++i) {
    if (strncmp(argv[i], "out=", 4) == 0 && strlen(argv[i] + 4) < sizeof out_path) strcpy(out_path, argv[i] + 4);
  }
  if (out_path[0] == '\0') {
    fprintf(stderr, "qemu_insn_count: missing argument out=FILE (-plugin libqemu_insn_count.so,out=FILE)\n");
    return -1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_guest_exit, NULL);
  return 0;
}
