// LD_PRELOAD shim for the MPI tests: every socket Open MPI opens stays on
// the loopback interface. Open MPI 4.1's runtime (ORTE oob/tcp,
// oob_tcp_listener.c) binds its listeners to INADDR_ANY and in6addr_any
// whatever oob_tcp_if_include says; here a wildcard IPv4 bind becomes
// 127.0.0.1, and IPv6 sockets are refused (EAFNOSUPPORT), which ORTE takes
// as "no IPv6". Test-only: never linked into the raytracer.
//
// In sanitizer builds (RT_KEEP_PLUGINS_LOADED) it also makes dlclose a no-op:
// MPI_Finalize unloads Open MPI's plugins (mca_*.so), and LeakSanitizer,
// which looks at exit, would then see what they still held as leaked and
// could not name the library (<unknown module>) to suppress it.
#include <dlfcn.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>

extern "C" {

int socket(int domain, int type, int protocol) {
    using Socket = int (*)(int, int, int);
    static Socket real = reinterpret_cast<Socket>(dlsym(RTLD_NEXT, "socket"));
    if (domain == AF_INET6) {
        errno = EAFNOSUPPORT;
        return -1;
    }
    return real(domain, type, protocol);
}

int bind(int fd, const struct sockaddr *address, socklen_t length) {
    using Bind = int (*)(int, const struct sockaddr *, socklen_t);
    static Bind real = reinterpret_cast<Bind>(dlsym(RTLD_NEXT, "bind"));
    if (address && address->sa_family == AF_INET && length >= socklen_t(sizeof(sockaddr_in))) {
        sockaddr_in in;
        std::memcpy(&in, address, sizeof(in));
        if (in.sin_addr.s_addr == htonl(INADDR_ANY)) {
            in.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            return real(fd, reinterpret_cast<const sockaddr *>(&in), sizeof(in));
        }
    }
    return real(fd, address, length);
}

#ifdef RT_KEEP_PLUGINS_LOADED
int dlclose(void *) { return 0; }
#endif

}  // extern "C"
