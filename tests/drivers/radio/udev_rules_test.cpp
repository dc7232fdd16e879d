// systemd/99-fbpf-crazyradio.rules: both Crazyradio IDs, group fbpf, well-formed udev lines
// (udevadm is not installed here, so the format is checked by hand).
#include <fstream>
#include <regex>
#include <set>
#include <string>

#include <gtest/gtest.h>

TEST(UdevRules, CrazyradioAndBootloaderForGroupFbpf) {
  std::ifstream file(FBPF_SOURCE_DIR "/systemd/99-fbpf-crazyradio.rules");
  ASSERT_TRUE(file) << "systemd/99-fbpf-crazyradio.rules is missing";
  const std::regex rule(
      R"re(^SUBSYSTEM=="usb", ATTRS\{idVendor\}=="([0-9a-f]{4})", ATTRS\{idProduct\}=="([0-9a-f]{4})", MODE="0664", GROUP="fbpf"$)re");
  std::set<std::string> ids;
  std::string line;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    std::smatch m;
    ASSERT_TRUE(std::regex_match(line, m, rule)) << "malformed rule: " << line;
    ids.insert(m[1].str() + ":" + m[2].str());
  }
  EXPECT_EQ(ids, (std::set<std::string>{"1915:7777", "1915:0101"}));
}
