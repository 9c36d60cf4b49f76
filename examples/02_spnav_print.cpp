// An ordinary libspnav program, nothing of markerservo in it: connects to the space-mouse
// daemon (spacenavd, or markerservo's drop-in when SPNAV_SOCKET names its socket) and prints
// what it is told (docs/sinks.md, "Space mouse").
//
//   SPNAV_SOCKET=/run/user/1000/markerservo-spnav.sock 02_spnav_print [EVENTS [TIMEOUT_S]]
//
// Prints the protocol and the device, then one line per event: "motion x y z rx ry rz period"
// or "button N press|release". Stops after EVENTS events (default: never), when the daemon
// closes the connection ("closed"), or after TIMEOUT_S seconds without an event ("timeout").
#include <poll.h>
#include <spnav.h>

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  const long events = argc > 1 ? std::atol(argv[1]) : -1;
  const int timeout_ms = argc > 2 ? std::atoi(argv[2]) * 1000 : -1;
  if (spnav_open() == -1) {
    std::fprintf(stderr, "cannot connect to the space-mouse daemon\n");
    return 1;
  }
  char name[128] = "";
  spnav_client_name("02_spnav_print");
  spnav_dev_name(name, sizeof name);
  std::printf("protocol %d\ndevice %s\naxes %d\nbuttons %d\n", spnav_protocol(), name,
              spnav_dev_axes(), spnav_dev_buttons());
  std::fflush(stdout);
  int status = 0;
  for (long n = 0; events < 0 || n < events; ++n) {
    pollfd p{spnav_fd(), POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) {
      std::printf("timeout\n");
      status = 3;
      break;
    }
    spnav_event e;
    if (spnav_wait_event(&e) == 0) {
      std::printf("closed\n");
      break;
    }
    if (e.type == SPNAV_EVENT_MOTION) {
      std::printf("motion %d %d %d %d %d %d %u\n", e.motion.x, e.motion.y, e.motion.z, e.motion.rx,
                  e.motion.ry, e.motion.rz, e.motion.period);
    } else if (e.type == SPNAV_EVENT_BUTTON) {
      std::printf("button %d %s\n", e.button.bnum, e.button.press ? "press" : "release");
    } else {
      std::printf("event %d\n", e.type);
    }
    std::fflush(stdout);
  }
  spnav_close();
  return status;
}
