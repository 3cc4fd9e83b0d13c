// seccomp-exec: loads the seccomp filter convoyd@.service asks systemd for, then execs a
// command under it. For run.sh, which reproduces the unit's sandbox without PID 1 systemd.
//
//   seccomp-exec ALLOWED_SYSCALLS_FILE -- COMMAND [ARG...]
//
// What it reproduces, as systemd 252 builds it (src/shared/seccomp-util.c):
//   SystemCallFilter=@system-service ~@privileged  an allow list, read from the file
//       (one name a line, run.sh expands the groups with systemd-analyze); anything
//       else kills the process (systemd's default action, SIGSYS)
//   SystemCallArchitectures=native          a non-native call kills (libseccomp's bad-arch action)
//   RestrictAddressFamilies=AF_UNIX AF_INET AF_INET6 AF_NETLINK AF_CAN
//                                           socket() with another family: EAFNOSUPPORT
//   MemoryDenyWriteExecute=yes              mmap/mprotect/pkey_mprotect asking for W and X,
//                                           mprotect/pkey_mprotect asking X, shmat SHM_EXEC: EPERM
//   LockPersonality=yes                     personality() other than PER_LINUX or a query
//   RestrictNamespaces=yes                  unshare/clone with a CLONE_NEW* flag; setns: EPERM;
//                                           clone3: ENOSYS (its flags cannot be inspected)
// Where systemd answers EPERM for the personality, unshare and clone calls above, this
// filter kills the process: stricter, never looser (overlapping rules of different
// actions are not reliable in libseccomp).
//   NoNewPrivileges=yes                     PR_SET_NO_NEW_PRIVS (also needed to load the filter)
#define _GNU_SOURCE
#include <errno.h>
#include <sched.h>
#include <seccomp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/personality.h>
#include <sys/prctl.h>
#include <sys/shm.h>
#include <sys/socket.h>
#include <unistd.h>

static void die(const char* what, int rc) {
  fprintf(stderr, "seccomp-exec: %s: %s\n", what, strerror(rc < 0 ? -rc : rc));
  exit(127);
}

int main(int argc, char** argv) {
  if (argc < 4 || strcmp(argv[2], "--") != 0) {
    fprintf(stderr, "usage: seccomp-exec ALLOWED_SYSCALLS_FILE -- COMMAND [ARG...]\n");
    return 127;
  }
  scmp_filter_ctx ctx = seccomp_init(SCMP_ACT_KILL_PROCESS);
  if (!ctx) die("seccomp_init", ENOMEM);
  FILE* f = fopen(argv[1], "r");
  if (!f) die(argv[1], errno);
  char name[128];
  int allowed = 0;
  while (fscanf(f, "%127s", name) == 1) {
    const int nr = seccomp_syscall_resolve_name(name);
    if (nr == __NR_SCMP_ERROR) continue;  // not on this architecture, as systemd skips it
    // The restricted calls get their own rules below.
    if (!strcmp(name, "socket") || !strcmp(name, "mmap") || !strcmp(name, "mprotect") ||
        !strcmp(name, "pkey_mprotect") || !strcmp(name, "shmat") || !strcmp(name, "personality") ||
        !strcmp(name, "unshare") || !strcmp(name, "clone") || !strcmp(name, "clone3") || !strcmp(name, "setns"))
      continue;
    int rc = seccomp_rule_add(ctx, SCMP_ACT_ALLOW, nr, 0);
    if (rc < 0) die(name, rc);
    ++allowed;
  }
  fclose(f);
  const int fams[] = {AF_UNIX, AF_INET, AF_INET6, AF_NETLINK, AF_CAN};
  for (unsigned k = 0; k < sizeof fams / sizeof fams[0]; ++k)
    if (seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(socket), 1, SCMP_A0(SCMP_CMP_EQ, fams[k])) < 0) die("socket", EINVAL);
  // Every other family below AF_MAX: EAFNOSUPPORT (one rule each: rules of different
  // actions must not overlap); above AF_MAX the process is killed (stricter than systemd).
  for (int fam = 0; fam < AF_MAX; ++fam) {
    int ok = 0;
    for (unsigned k = 0; k < sizeof fams / sizeof fams[0]; ++k) ok |= fam == fams[k];
    if (!ok) seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EAFNOSUPPORT), SCMP_SYS(socket), 1, SCMP_A0(SCMP_CMP_EQ, fam));
  }
  // mmap: allowed unless PROT_WRITE and PROT_EXEC together.
  const int wx = PROT_WRITE | PROT_EXEC;
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(mmap), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, wx, 0));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(mmap), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, wx, PROT_WRITE));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(mmap), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, wx, PROT_EXEC));
  seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EPERM), SCMP_SYS(mmap), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, wx, wx));
  // mprotect, pkey_mprotect: no PROT_EXEC at all (systemd: nothing made executable later).
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(mprotect), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, PROT_EXEC, 0));
  seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EPERM), SCMP_SYS(mprotect), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, PROT_EXEC, PROT_EXEC));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(pkey_mprotect), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, PROT_EXEC, 0));
  seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EPERM), SCMP_SYS(pkey_mprotect), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, PROT_EXEC, PROT_EXEC));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(shmat), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, SHM_EXEC, 0));
  seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EPERM), SCMP_SYS(shmat), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, SHM_EXEC, SHM_EXEC));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(personality), 1, SCMP_A0(SCMP_CMP_EQ, PER_LINUX));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(personality), 1, SCMP_A0(SCMP_CMP_EQ, 0xffffffff));
  const unsigned long ns = CLONE_NEWNS | CLONE_NEWUTS | CLONE_NEWIPC | CLONE_NEWUSER | CLONE_NEWPID | CLONE_NEWNET |
                           CLONE_NEWCGROUP | CLONE_NEWTIME;
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(clone), 1, SCMP_A0(SCMP_CMP_MASKED_EQ, ns, 0));
  seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(unshare), 1, SCMP_A0(SCMP_CMP_MASKED_EQ, ns, 0));
  seccomp_rule_add(ctx, SCMP_ACT_ERRNO(ENOSYS), SCMP_SYS(clone3), 0);
  seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EPERM), SCMP_SYS(setns), 0);
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) die("PR_SET_NO_NEW_PRIVS", errno);
  int rc = seccomp_load(ctx);
  if (rc < 0) die("seccomp_load", rc);
  fprintf(stderr, "seccomp-exec: %d system calls allowed, the rest kill the process\n", allowed);
  execvp(argv[3], argv + 3);
  die(argv[3], errno);
}
