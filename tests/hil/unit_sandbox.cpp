// SPDX-License-Identifier: Apache-2.0
// unit-sandbox: runs a program under the restrictions a systemd unit file gives its service, read
// from the unit itself, where no systemd runs (the HIL VM):
//   User/Group         a numeric --uid/--gid instead (the VM has no user database)
//   CapabilityBoundingSet, AmbientCapabilities
//                      the bounding set is cut to the first, the program keeps the second as a
//                      non-root user (permitted, effective, inheritable and ambient), as systemd does
//   NoNewPrivileges    PR_SET_NO_NEW_PRIVS
//   RestrictAddressFamilies
//                      a seccomp filter (libseccomp): socket() of any other family fails with
//                      EAFNOSUPPORT, as systemd's does
//   LimitRTPRIO, LimitMEMLOCK
//                      setrlimit
// --without CAP_X removes a capability from both sets (a unit without it). Before exec it checks
// the filter on itself (socket(AF_INET) must fail, AF_NETLINK and AF_CAN must not) and prints the
// sets it ended up with, prefixed "unit-sandbox: ", on stderr.
//
// usage: unit-sandbox --unit FILE --uid N --gid N [--without CAP_X]... -- PROGRAM [ARGS...]
#include <grp.h>
#include <linux/capability.h>
#include <seccomp.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

const char* const kCapNames[] = {
    "CAP_CHOWN", "CAP_DAC_OVERRIDE", "CAP_DAC_READ_SEARCH", "CAP_FOWNER", "CAP_FSETID", "CAP_KILL", "CAP_SETGID",
    "CAP_SETUID", "CAP_SETPCAP", "CAP_LINUX_IMMUTABLE", "CAP_NET_BIND_SERVICE", "CAP_NET_BROADCAST", "CAP_NET_ADMIN",
    "CAP_NET_RAW", "CAP_IPC_LOCK", "CAP_IPC_OWNER", "CAP_SYS_MODULE", "CAP_SYS_RAWIO", "CAP_SYS_CHROOT",
    "CAP_SYS_PTRACE", "CAP_SYS_PACCT", "CAP_SYS_ADMIN", "CAP_SYS_BOOT", "CAP_SYS_NICE", "CAP_SYS_RESOURCE",
    "CAP_SYS_TIME", "CAP_SYS_TTY_CONFIG", "CAP_MKNOD", "CAP_LEASE", "CAP_AUDIT_WRITE", "CAP_AUDIT_CONTROL",
    "CAP_SETFCAP", "CAP_MAC_OVERRIDE", "CAP_MAC_ADMIN", "CAP_SYSLOG", "CAP_WAKE_ALARM", "CAP_BLOCK_SUSPEND",
    "CAP_AUDIT_READ", "CAP_PERFMON", "CAP_BPF", "CAP_CHECKPOINT_RESTORE"};
constexpr int kCapCount = static_cast<int>(std::size(kCapNames));

const std::map<std::string, int> kFamilies = {
    {"AF_UNIX", AF_UNIX},     {"AF_LOCAL", AF_LOCAL},   {"AF_INET", AF_INET}, {"AF_INET6", AF_INET6},
    {"AF_NETLINK", AF_NETLINK}, {"AF_PACKET", AF_PACKET}, {"AF_CAN", AF_CAN},   {"AF_BLUETOOTH", AF_BLUETOOTH},
    {"AF_VSOCK", AF_VSOCK}};

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "unit-sandbox: error: %s\n", what.c_str());
  std::exit(125);
}
void sys(int r, const std::string& what) {
  if (r != 0) die(what + ": " + std::strerror(errno));
}

int cap_number(const std::string& name) {
  for (int c = 0; c < kCapCount; ++c)
    if (name == kCapNames[c]) return c;
  die("unknown capability '" + name + "'");
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The [Service] section's assignments; list settings accumulate and an empty assignment resets.
std::map<std::string, std::vector<std::string>> read_service(const std::string& path) {
  std::ifstream in(path);
  if (!in) die("cannot read the unit " + path);
  std::map<std::string, std::vector<std::string>> out;
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line[0] == '[') {
      section = line;
      continue;
    }
    const auto eq = line.find('=');
    if (section != "[Service]" || eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq);
    const std::vector<std::string> v = words(line.substr(eq + 1));
    if (v.empty()) {
      out[key].clear();
    } else {
      out[key].insert(out[key].end(), v.begin(), v.end());
    }
  }
  return out;
}

const std::vector<std::string>& setting(const std::map<std::string, std::vector<std::string>>& unit, const char* key) {
  const auto it = unit.find(key);
  if (it == unit.end()) die(std::string("the unit has no ") + key + "=");
  return it->second;
}

rlim_t limit_value(const std::string& v) { return v == "infinity" ? RLIM_INFINITY : std::stoull(v); }

std::string names(std::uint64_t caps) {
  std::string s;
  for (int c = 0; c < kCapCount; ++c)
    if ((caps >> c) & 1U) s += (s.empty() ? "" : " ") + std::string(kCapNames[c]);
  return s.empty() ? "(none)" : s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string unit_file;
  long uid = -1, gid = -1;
  std::vector<std::string> without;
  int prog = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") {
      prog = i + 1;
      break;
    }
    if (i + 1 >= argc) die("option " + a + " needs a value");
    if (a == "--unit") unit_file = argv[++i];
    else if (a == "--uid") uid = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--gid") gid = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--without") without.push_back(argv[++i]);
    else die("unknown argument " + a);
  }
  if (unit_file.empty() || uid <= 0 || gid <= 0 || prog < 0 || prog >= argc)
    die("usage: unit-sandbox --unit FILE --uid N --gid N [--without CAP_X]... -- PROGRAM [ARGS...]");

  const auto unit = read_service(unit_file);
  std::uint64_t bounding = 0, ambient = 0;
  for (const std::string& c : setting(unit, "CapabilityBoundingSet")) bounding |= 1ULL << cap_number(c);
  for (const std::string& c : setting(unit, "AmbientCapabilities")) ambient |= 1ULL << cap_number(c);
  for (const std::string& c : without) {
    bounding &= ~(1ULL << cap_number(c));
    ambient &= ~(1ULL << cap_number(c));
  }
  ambient &= bounding;
  std::vector<int> families;
  for (const std::string& f : setting(unit, "RestrictAddressFamilies")) {
    const auto it = kFamilies.find(f);
    if (it == kFamilies.end()) die("unknown address family '" + f + "'");
    families.push_back(it->second);
  }
  const std::vector<std::string>& nnp = setting(unit, "NoNewPrivileges");
  if (nnp.size() != 1 || nnp[0] != "yes") die("expected NoNewPrivileges=yes");
  // Raising a hard limit needs CAP_SYS_RESOURCE, which a container's root may lack: then the
  // program runs with the limit it inherited, and says so.
  for (const auto& [key, resource] : {std::pair{"LimitRTPRIO", RLIMIT_RTPRIO}, std::pair{"LimitMEMLOCK", RLIMIT_MEMLOCK}}) {
    const auto it = unit.find(key);
    if (it == unit.end() || it->second.empty()) continue;
    const rlimit l{limit_value(it->second.back()), limit_value(it->second.back())};
    if (::setrlimit(resource, &l) != 0)
      std::fprintf(stderr, "unit-sandbox: warning: %s=%s not applied: %s\n", key, it->second.back().c_str(),
                   std::strerror(errno));
  }

  // Capabilities: cut the bounding set (needs CAP_SETPCAP, so first), keep the permitted set
  // across the change of user, then leave exactly the ambient set.
  for (int c = 0; c < kCapCount; ++c)
    if (((bounding >> c) & 1U) == 0 && ::prctl(PR_CAPBSET_READ, c, 0, 0, 0) == 1)
      sys(::prctl(PR_CAPBSET_DROP, c, 0, 0, 0), std::string("PR_CAPBSET_DROP ") + kCapNames[c]);
  sys(::prctl(PR_SET_KEEPCAPS, 1, 0, 0, 0), "PR_SET_KEEPCAPS");
  sys(::setgroups(0, nullptr), "setgroups");
  sys(::setresgid(static_cast<gid_t>(gid), static_cast<gid_t>(gid), static_cast<gid_t>(gid)), "setresgid");
  sys(::setresuid(static_cast<uid_t>(uid), static_cast<uid_t>(uid), static_cast<uid_t>(uid)), "setresuid");
  __user_cap_header_struct hdr{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  for (int w = 0; w < 2; ++w) {
    const auto bits = static_cast<std::uint32_t>(ambient >> (32 * w));
    data[w].effective = data[w].permitted = data[w].inheritable = bits;
  }
  sys(static_cast<int>(::syscall(SYS_capset, &hdr, data)), "capset");
  for (int c = 0; c < kCapCount; ++c)
    if ((ambient >> c) & 1U)
      sys(::prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_RAISE, c, 0, 0), std::string("PR_CAP_AMBIENT_RAISE ") + kCapNames[c]);
  sys(::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "PR_SET_NO_NEW_PRIVS");

  // RestrictAddressFamilies: every other family, and any number past AF_MAX, is refused.
  scmp_filter_ctx ctx = ::seccomp_init(SCMP_ACT_ALLOW);
  if (ctx == nullptr) die("seccomp_init failed");
  for (int af = 0; af < AF_MAX; ++af)
    if (std::find(families.begin(), families.end(), af) == families.end())
      sys(-::seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EAFNOSUPPORT), SCMP_SYS(socket), 1,
                              SCMP_A0(SCMP_CMP_EQ, static_cast<scmp_datum_t>(af))),
          "seccomp_rule_add");
  sys(-::seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EAFNOSUPPORT), SCMP_SYS(socket), 1,
                          SCMP_A0(SCMP_CMP_GE, static_cast<scmp_datum_t>(AF_MAX))),
      "seccomp_rule_add");
  sys(-::seccomp_load(ctx), "seccomp_load");
  ::seccomp_release(ctx);

  // What the program gets, checked on this process.
  sys(static_cast<int>(::syscall(SYS_capget, &hdr, data)), "capget");
  const std::uint64_t eff = data[0].effective | (static_cast<std::uint64_t>(data[1].effective) << 32);
  std::uint64_t amb = 0, bnd = 0;
  for (int c = 0; c < kCapCount; ++c) {
    if (::prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_IS_SET, c, 0, 0) == 1) amb |= 1ULL << c;
    if (::prctl(PR_CAPBSET_READ, c, 0, 0, 0) == 1) bnd |= 1ULL << c;
  }
  std::fprintf(stderr, "unit-sandbox: uid %d gid %d, no_new_privs %d\n", static_cast<int>(::getuid()),
               static_cast<int>(::getgid()), ::prctl(PR_GET_NO_NEW_PRIVS, 0, 0, 0, 0));
  std::fprintf(stderr, "unit-sandbox: ambient: %s\n", names(amb).c_str());
  std::fprintf(stderr, "unit-sandbox: effective: %s\n", names(eff).c_str());
  std::fprintf(stderr, "unit-sandbox: bounding: %s\n", names(bnd).c_str());
  for (const char* name : {"AF_UNIX", "AF_NETLINK", "AF_CAN", "AF_INET", "AF_INET6", "AF_PACKET"}) {
    const int af = kFamilies.at(name);
    const int fd = ::socket(af, af == AF_CAN ? SOCK_RAW : SOCK_DGRAM, af == AF_CAN ? 1 /* CAN_RAW */ : 0);
    const int err = errno;
    std::fprintf(stderr, "unit-sandbox: socket(%s): %s\n", name,
                 fd >= 0 ? "allowed" : (err == EAFNOSUPPORT ? "refused (EAFNOSUPPORT)" : std::strerror(err)));
    if (fd >= 0) ::close(fd);
  }
  ::execv(argv[prog], argv + prog);
  die(std::string("exec ") + argv[prog] + ": " + std::strerror(errno));
}
