// systemd/99-fbpf-crazyradio.rules: both Crazyradio IDs, group fbpf, well-formed udev lines
// (udevadm is not installed here, so the format is checked by hand).
#include <cctype>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

TEST(UdevRules, CrazyradioAndBootloaderForGroupFbpf) {
  std::ifstream file(FBPF_SOURCE_DIR "/systemd/99-fbpf-crazyradio.rules");
  ASSERT_TRUE(file) << "systemd/99-fbpf-crazyradio.rules is missing";
  // Every rule: SUBSYSTEM=="usb", ATTRS{idVendor}=="VVVV", ATTRS{idProduct}=="PPPP",
  // MODE="0664", GROUP="fbpf" (std::regex trips GCC 12's -Wmaybe-uninitialized under ASan).
  const std::string head = R"(SUBSYSTEM=="usb", ATTRS{idVendor}==")";
  const std::string middle = R"(", ATTRS{idProduct}==")";
  const std::string tail = R"(", MODE="0664", GROUP="fbpf")";
  std::set<std::string> ids;
  std::string line;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    const bool shaped = line.size() == head.size() + 4 + middle.size() + 4 + tail.size() &&
                        line.starts_with(head) && line.ends_with(tail) &&
                        line.compare(head.size() + 4, middle.size(), middle) == 0;
    ASSERT_TRUE(shaped) << "malformed rule: " << line;
    const std::string vendor = line.substr(head.size(), 4);
    const std::string product = line.substr(head.size() + 4 + middle.size(), 4);
    for (char c : vendor + product) {
      EXPECT_TRUE(std::isxdigit(static_cast<unsigned char>(c)) && !std::isupper(c)) << line;
    }
    ids.insert(vendor + ":" + product);
  }
  EXPECT_EQ(ids, (std::set<std::string>{"1915:7777", "1915:0101"}));
}
