// libFuzzer target for the capture reader (drivers/mocap/natnet/capture_file.hpp): any bytes as a
// pcap or pcapng file, read through libpcap, the link layers, IPv4 and UDP headers and the
// fragment reassembly. It must never crash, read out of bounds (ASan) or hit undefined
// behaviour (UBSan); bad input is an error or counted.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "drivers/mocap/natnet/capture_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) {
    return 0;
  }
  // fmemopen reads the input in place (its buffer is not written in "r" mode).
  std::FILE* file = fmemopen(const_cast<std::uint8_t*>(data), size, "r");
  if (file == nullptr) {
    return 0;
  }
  std::size_t bytes = 0;
  (void)fbpf::drivers::mocap::natnet::read_udp_capture(
      file, "fuzz", [&](const fbpf::drivers::mocap::natnet::UdpDatagram& d) {
        bytes += d.payload.size();
        for (const std::uint8_t b : d.payload) {
          bytes += b;  // touch every byte delivered
        }
      });
  return 0;
}
