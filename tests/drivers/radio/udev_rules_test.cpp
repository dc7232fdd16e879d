// systemd/*.rules (70-fbpf.rules): the devices fbpf needs, given so that nobody loses them --
// plugdev keeps the Crazyradio and the Crazyflie (Bitcraze's group), the seat's user gets them
// (TAG+="uaccess", set before 73-seat-late.rules), video keeps the capture card -- and
// fbpfd.service joins plugdev and video. Debian 12's udevadm has no `verify` (systemd 254), and
// udevadm is not installed here: the rules are parsed by hand, every key, operator and value.
#include <cctype>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

struct Term {
  std::string key;  // SUBSYSTEM, ATTR{idVendor}, TAG, ...
  std::string op;   // == != = += -= :=
  std::string value;
};
using Rule = std::vector<Term>;

bool is_match(const std::string& op) {
  return op == "==" || op == "!=";
}

// One rule line: KEY[{attr}] OP "value", separated by commas. nullopt: not well formed.
std::optional<Rule> parse_rule(const std::string& line) {
  Rule rule;
  std::size_t i = 0;
  const auto skip_blanks = [&] {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) {
      ++i;
    }
  };
  while (true) {
    skip_blanks();
    Term term;
    while (i < line.size() && (std::isupper(static_cast<unsigned char>(line[i])) != 0)) {
      term.key += line[i++];
    }
    if (term.key.empty()) {
      return std::nullopt;
    }
    if (i < line.size() && line[i] == '{') {
      const std::size_t close = line.find('}', i);
      if (close == std::string::npos || close == i + 1) {
        return std::nullopt;
      }
      term.key += line.substr(i, close - i + 1);
      i = close + 1;
    }
    for (const char* op : {"==", "!=", "+=", "-=", ":=", "="}) {
      if (line.compare(i, std::char_traits<char>::length(op), op) == 0) {
        term.op = op;
        break;
      }
    }
    if (term.op.empty()) {
      return std::nullopt;
    }
    i += term.op.size();
    if (i >= line.size() || line[i] != '"') {
      return std::nullopt;
    }
    const std::size_t close = line.find('"', i + 1);
    if (close == std::string::npos) {
      return std::nullopt;
    }
    term.value = line.substr(i + 1, close - i - 1);
    i = close + 1;
    rule.push_back(term);
    skip_blanks();
    if (i == line.size()) {
      return rule;
    }
    if (line[i] != ',') {
      return std::nullopt;
    }
    ++i;
  }
}

std::optional<std::string> find(const Rule& rule, const std::string& key, const std::string& op) {
  for (const Term& t : rule) {
    if (t.key == key && t.op == op) {
      return t.value;
    }
  }
  return std::nullopt;
}

struct RulesFile {
  std::filesystem::path path;
  std::vector<Rule> rules;
};

// The one rules file systemd/ ships, parsed (a test failure for each malformed line).
RulesFile load_rules() {
  RulesFile out;
  for (const auto& entry : std::filesystem::directory_iterator(FBPF_SOURCE_DIR "/systemd")) {
    if (entry.path().extension() == ".rules") {
      EXPECT_TRUE(out.path.empty()) << "two rules files: " << out.path << ", " << entry.path();
      out.path = entry.path();
    }
  }
  if (out.path.empty()) {
    ADD_FAILURE() << "no systemd/*.rules";
    return out;
  }
  std::ifstream file(out.path);
  std::string line;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    auto rule = parse_rule(line);
    if (!rule) {
      ADD_FAILURE() << "malformed rule: " << line;
      continue;
    }
    out.rules.push_back(*rule);
  }
  return out;
}

}  // namespace

TEST(UdevRules, ParserRejectsMalformedLines) {
  EXPECT_TRUE(parse_rule(R"(SUBSYSTEM=="usb", ATTR{idVendor}=="1915", TAG+="uaccess")"));
  EXPECT_FALSE(parse_rule(R"(SUBSYSTEM=="usb" ATTR{idVendor}=="1915")"));  // no comma
  EXPECT_FALSE(parse_rule(R"(SUBSYSTEM=="usb", GROUP=plugdev)"));          // unquoted
  EXPECT_FALSE(parse_rule(R"(SUBSYSTEM=="usb", ATTR{}=="1915")"));         // empty attribute
  EXPECT_FALSE(parse_rule(R"(SUBSYSTEM=="usb", MODE="0664)"));             // open quote
  EXPECT_FALSE(parse_rule(R"(SUBSYSTEM=="usb", )"));                       // trailing comma
}

TEST(UdevRules, SortBeforeSeatLateSoThatUaccessApplies) {
  const RulesFile rules = load_rules();
  const std::string name = rules.path.filename().string();
  ASSERT_GE(name.size(), 3U);
  ASSERT_TRUE(std::isdigit(static_cast<unsigned char>(name[0])) != 0 &&
              std::isdigit(static_cast<unsigned char>(name[1])) != 0 && name[2] == '-')
      << name;
  EXPECT_LT(std::stoi(name.substr(0, 2)), 73) << name << " sorts after 73-seat-late.rules";
}

TEST(UdevRules, UsbDevicesStayWithPlugdevAndTheSeat) {
  const RulesFile rules = load_rules();
  std::set<std::string> ids;
  for (const Rule& rule : rules.rules) {
    if (find(rule, "SUBSYSTEM", "==") != "usb") {
      continue;
    }
    const auto vendor = find(rule, "ATTR{idVendor}", "==");
    const auto product = find(rule, "ATTR{idProduct}", "==");
    ASSERT_TRUE(vendor && product) << "a usb rule without ATTR{idVendor} and ATTR{idProduct}";
    for (char c : *vendor + *product) {
      EXPECT_TRUE(std::isxdigit(static_cast<unsigned char>(c)) && !std::isupper(c))
          << *vendor << ":" << *product;
    }
    const std::string id = *vendor + ":" + *product;
    // The device node only (interfaces have none), as Bitcraze's rules give it: group plugdev,
    // mode 0664, and the seat's user through uaccess.
    EXPECT_EQ(find(rule, "ENV{DEVTYPE}", "=="), "usb_device") << id;
    EXPECT_EQ(find(rule, "GROUP", "="), "plugdev") << id;
    EXPECT_EQ(find(rule, "MODE", "="), "0664") << id;
    EXPECT_EQ(find(rule, "TAG", "+="), "uaccess") << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids, (std::set<std::string>{"1915:7777", "1915:0101", "0483:5740"}));
}

TEST(UdevRules, CaptureCardStaysWithVideoAndTheSeat) {
  const RulesFile rules = load_rules();
  int found = 0;
  for (const Rule& rule : rules.rules) {
    if (find(rule, "SUBSYSTEM", "==") == "video4linux") {
      ++found;
      EXPECT_EQ(find(rule, "GROUP", "="), "video");
      EXPECT_EQ(find(rule, "TAG", "+="), "uaccess");
    }
  }
  EXPECT_EQ(found, 1);
}

TEST(UdevRules, TakeNothingFromAnyone) {
  const RulesFile rules = load_rules();
  ASSERT_FALSE(rules.rules.empty());
  const std::set<std::string> assigned_keys = {"GROUP", "MODE", "TAG"};
  for (const Rule& rule : rules.rules) {
    bool matches = false;
    for (const Term& t : rule) {
      matches = matches || is_match(t.op);
      if (is_match(t.op)) {
        continue;
      }
      // Only group, mode and tags; never final (":=", which would overrule Bitcraze's or the
      // admin's later rules), never removing a tag, never an owner, a group of our own or RUN.
      EXPECT_TRUE(assigned_keys.contains(t.key)) << t.key << t.op << t.value;
      EXPECT_TRUE(t.op == "=" || t.op == "+=") << t.key << t.op << t.value;
      if (t.key == "GROUP") {
        EXPECT_TRUE(t.value == "plugdev" || t.value == "video") << t.value;
      }
      if (t.key == "MODE") {
        // Group read/write, nothing executable, nothing writable by others.
        const unsigned long mode = std::stoul(t.value, nullptr, 8);
        EXPECT_EQ(mode & 060U, 060U) << t.value;
        EXPECT_EQ(mode & 0113U, 0U) << t.value;
      }
    }
    EXPECT_TRUE(matches) << "a rule without a match applies to every device";
  }
}

TEST(UdevRules, TheServiceJoinsTheDevicesGroups) {
  std::ifstream unit(FBPF_SOURCE_DIR "/systemd/fbpfd.service.in");
  ASSERT_TRUE(unit);
  std::set<std::string> groups;
  std::set<std::string> devices;
  std::string line;
  while (std::getline(unit, line)) {
    std::istringstream words(line.substr(line.find('=') + 1));
    std::string word;
    if (line.starts_with("SupplementaryGroups=")) {
      while (words >> word) {
        groups.insert(word);
      }
    } else if (line.starts_with("DeviceAllow=")) {
      std::string access;
      words >> word >> access;
      EXPECT_EQ(access, "rw") << line;
      devices.insert(word);
    }
  }
  EXPECT_EQ(groups, (std::set<std::string>{"plugdev", "video"}));
  EXPECT_EQ(devices, (std::set<std::string>{"char-usb_device", "char-video4linux"}));
}
