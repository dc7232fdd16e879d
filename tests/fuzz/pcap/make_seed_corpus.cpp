// Writes the seed corpus of fuzz_pcap into the folder given: captures of whole and fragmented
// UDP datagrams (in order and not), and of malformed fragments.
#include <string>
#include <vector>

#include "tests/support/pcap_writer.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    return 2;
  }
  const std::string dir = argv[1];
  namespace t = fbpf::test;
  t::Bytes payload(3000);
  for (std::size_t i = 0; i < payload.size(); ++i) {
    payload[i] = static_cast<std::uint8_t>(i * 13);
  }
  const t::Bytes udp = t::udp_datagram(1510, 1511, payload);
  const t::Bytes small = t::udp_datagram(1510, 1511, t::Bytes(40, 7));
  auto fragments = t::fragment(1, udp);
  std::vector<t::Bytes> reversed(fragments.rbegin(), fragments.rend());
  reversed.push_back(t::fragment(2, small)[0]);
  const std::uint8_t* p = udp.data();
  const std::vector<t::Bytes> bad = {
      t::ipv4_frame(3, 0, true, p, 1480),        t::ipv4_frame(3, 8, true, p, 1480),
      t::ipv4_frame(4, 8191 * 8, false, p, 100), t::ipv4_frame(5, 0, true, p, 1001),
      t::ipv4_frame(6, 0, true, p, 0),           t::ipv4_frame(7, 0, true, p, 8),
      t::ipv4_frame(7, 8, false, p + 8, 8)};
  const bool ok = t::write_pcap(dir + "/whole", t::fragment(1, small)) &&
                  t::write_pcap(dir + "/fragments_in_order", fragments) &&
                  t::write_pcap(dir + "/fragments_reversed", reversed) &&
                  t::write_pcap(dir + "/bad_fragments", bad);
  return ok ? 0 : 1;
}
