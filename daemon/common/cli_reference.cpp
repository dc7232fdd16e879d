#include "daemon/common/cli_reference.hpp"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <vector>

namespace fbpf::common {

namespace {

// Subcommands and options a user sees: those in a group (CLI11 hides the group "").
std::vector<const CLI::App*> visible_subcommands(const CLI::App& app) {
  return app.get_subcommands([](const CLI::App* s) { return !s->get_group().empty(); });
}
std::vector<const CLI::Option*> visible_options(const CLI::App& app) {
  return app.get_options([](const CLI::Option* o) { return !o->get_group().empty(); });
}

// troff text: backslashes and hyphens escaped, a line never starting with a control character,
// URIs breakable after their separators.
std::string roff(std::string_view text) {
  std::string out;
  bool line_start = true;
  for (const char c : text) {
    if (line_start && (c == '.' || c == '\'')) {
      out += "\\&";
    }
    if (c == '\\') {
      out += "\\e";
    } else if (c == '-') {
      out += "\\-";
    } else if (c == '&' || c == '?' || c == '|' || c == '/') {
      out += c;
      out += "\\:";  // a break point without a hyphen: URIs are long words
    } else {
      out += c;
    }
    line_start = c == '\n';
  }
  return out;
}

// "fbpf: offline tools" -> "offline tools": the NAME line says the name itself.
std::string_view without_name_prefix(std::string_view description, std::string_view name) {
  if (description.starts_with(name) && description.substr(name.size()).starts_with(": ")) {
    return description.substr(name.size() + 2);
  }
  return description;
}

// An option that takes a value, as CLI11's own help tells them apart (flags have no type name).
bool takes_value(const CLI::Option& o) {
  return o.get_type_size() != 0 && !o.get_type_name().empty();
}

// "-v, --verbose VALUE" in bold and italics.
std::string option_label(const CLI::Option& o) {
  if (o.get_positional()) {
    return "\\fI" + roff(o.get_name()) + "\\fR";
  }
  std::string label;
  for (const std::string& s : o.get_snames()) {
    label += (label.empty() ? "" : ", ") + std::string("\\fB\\-") + roff(s) + "\\fR";
  }
  for (const std::string& l : o.get_lnames()) {
    label += (label.empty() ? "" : ", ") + std::string("\\fB\\-\\-") + roff(l) + "\\fR";
  }
  if (takes_value(o)) {
    label += " \\fI" + roff(o.get_type_name()) + "\\fR";
  }
  return label;
}

void man_options(std::string& out, const CLI::App& app) {
  for (const CLI::Option* o : visible_options(app)) {
    out += ".TP\n" + option_label(*o) + "\n" + roff(o->get_description()) + "\n";
  }
}

// "fbpf radio ping" for a subcommand; `name` is the root's (CLI11 leaves it empty).
std::string command_path(const CLI::App& app, std::string_view name) {
  std::string path = app.get_name();
  for (const CLI::App* p = app.get_parent(); p != nullptr; p = p->get_parent()) {
    path = (p->get_parent() == nullptr ? std::string(name) : p->get_name()) + " " + path;
  }
  return path;
}

std::string synopsis_arguments(const CLI::App& app) {
  std::string out;
  for (const CLI::Option* o : visible_options(app)) {
    if (o->get_positional()) {
      out += o->get_required() ? " \\fI" + roff(o->get_name()) + "\\fR"
                               : " [\\fI" + roff(o->get_name()) + "\\fR]";
    }
  }
  return out;
}

void man_commands(std::string& out, const CLI::App& app, std::string_view name) {
  for (const CLI::App* sub : visible_subcommands(app)) {
    const bool has_children = !visible_subcommands(*sub).empty();
    out += ".SS \"" + roff(command_path(*sub, name)) + (has_children ? " COMMAND" : "") + "\"\n";
    out += roff(sub->get_description()) + "\n";
    man_options(out, *sub);
    man_commands(out, *sub, name);
  }
}

// A shell word for a bash `case` pattern: only [A-Za-z0-9_./-] reach here in practice; others
// are quoted.
std::string shell_quoted(std::string_view word) {
  std::string out = "'";
  for (const char c : word) {
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  }
  return out + "'";
}

struct Level {
  std::string path;  // "/radio/ping"
  const CLI::App* app;
};

void collect(const CLI::App& app, const std::string& path, std::vector<Level>& out) {
  out.push_back({path, &app});
  for (const CLI::App* sub : visible_subcommands(app)) {
    collect(*sub, path + "/" + sub->get_name(), out);
  }
}

std::vector<std::string> option_words(const CLI::App& app) {
  std::vector<std::string> words;
  for (const CLI::Option* o : visible_options(app)) {
    for (const std::string& s : o->get_snames())
      words.push_back("-" + s);
    for (const std::string& l : o->get_lnames())
      words.push_back("--" + l);
  }
  return words;
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) {
    out += (out.empty() ? "" : " ") + w;
  }
  return out;
}

}  // namespace

std::string man_page(const CLI::App& app, std::string_view name, std::string_view version,
                     std::string_view see_also) {
  std::string upper(name);
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  const std::string description(without_name_prefix(app.get_description(), name));
  std::string out;
  out += ".\\\" Generated by `" + std::string(name) +
         " --man-page` from its command-line definitions; do not edit.\n";
  out += ".TH " + upper + " 1 \"\" \"" + roff(version) + "\" \"fbpf manual\"\n";
  // Ragged right, no hyphenation: URIs and paths are long words that must stay whole.
  out += ".ad l\n.nh\n";
  // NAME is one line: the description's first; DESCRIPTION all of it.
  std::string summary = description.substr(0, description.find('\n'));
  if (summary.ends_with('.')) {
    summary.pop_back();
  }
  out += ".SH NAME\n" + roff(name) + " \\- " + roff(summary) + "\n";
  out += ".SH SYNOPSIS\n.B " + roff(name) + "\n[\\fIOPTIONS\\fR]";
  const bool has_commands = !visible_subcommands(app).empty();
  out += has_commands ? " \\fICOMMAND\\fR [\\fIARGS\\fR]\n" : synopsis_arguments(app) + "\n";
  out += ".SH DESCRIPTION\n" + roff(description) + (description.ends_with('.') ? "\n" : ".\n");
  if (!app.get_footer().empty()) {
    out += ".PP\n" + roff(app.get_footer()) + "\n";
  }
  out += ".SH OPTIONS\n";
  man_options(out, app);
  if (has_commands) {
    out += ".SH COMMANDS\n";
    man_commands(out, app, name);
  }
  if (!see_also.empty()) {
    out += ".SH SEE ALSO\n" + roff(see_also) + "\n";
  }
  return out;
}

std::string bash_completion(const CLI::App& app, std::string_view name) {
  std::string function = "_";
  for (const char c : name) {
    function += std::isalnum(static_cast<unsigned char>(c)) != 0 ? c : '_';
  }
  std::vector<Level> levels;
  collect(app, "", levels);

  std::string out = "# bash completion for " + std::string(name) + ", generated by `" +
                    std::string(name) + " --bash-completion`; do not edit.\n";
  out += function + "() {\n";
  out += "  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]} path= i\n";
  // The deepest subcommand named so far.
  out += "  for ((i = 1; i < COMP_CWORD; i++)); do\n    case \"$path/${COMP_WORDS[i]}\" in\n";
  std::vector<std::string> paths;
  for (const Level& l : levels) {
    if (!l.path.empty()) paths.push_back(shell_quoted(l.path));
  }
  if (!paths.empty()) {
    std::string alternatives;
    for (const std::string& p : paths) {
      alternatives += (alternatives.empty() ? "" : "|") + p;
    }
    out += "      " + alternatives + ") path=\"$path/${COMP_WORDS[i]}\" ;;\n";
  }
  out += "    esac\n  done\n";
  // After an option that takes a value: files (paths, URIs and numbers are typed).
  std::vector<std::string> valued;
  for (const Level& l : levels) {
    for (const CLI::Option* o : visible_options(*l.app)) {
      if (o->get_positional() || !takes_value(*o)) continue;
      for (const std::string& s : o->get_snames())
        valued.push_back(shell_quoted(l.path + ":-" + s));
      for (const std::string& n : o->get_lnames())
        valued.push_back(shell_quoted(l.path + ":--" + n));
    }
  }
  if (!valued.empty()) {
    std::string alternatives;
    for (const std::string& v : valued) {
      alternatives += (alternatives.empty() ? "" : "|") + v;
    }
    out += "  case \"$path:$prev\" in\n    " + alternatives +
           ")\n      mapfile -t COMPREPLY < <(compgen -f -- \"$cur\")\n      return ;;\n  esac\n";
  }
  out += "  local words=\n  case \"$path\" in\n";
  for (const Level& l : levels) {
    std::vector<std::string> words;
    for (const CLI::App* sub : visible_subcommands(*l.app))
      words.push_back(sub->get_name());
    const auto options = visible_options(*l.app);
    const bool positionals = std::any_of(options.begin(), options.end(),
                                         [](const CLI::Option* o) { return o->get_positional(); });
    const bool leaf = words.empty() && positionals;
    for (const std::string& w : option_words(*l.app))
      words.push_back(w);
    out += "    " + shell_quoted(l.path) + ")\n";
    if (leaf) {
      // A leaf's positionals are mostly paths and URIs: files, unless an option is being typed.
      out +=
          "      if [[ $cur != -* ]]; then\n        mapfile -t COMPREPLY < <(compgen -f -- "
          "\"$cur\")\n        return\n      fi\n";
    }
    out += "      words=" + shell_quoted(join(words)) + " ;;\n";
  }
  out += "  esac\n  mapfile -t COMPREPLY < <(compgen -W \"$words\" -- \"$cur\")\n}\n";
  out += "complete -F " + function + " " + std::string(name) + "\n";
  return out;
}

bool print_reference_if_asked(int argc, char** argv, const CLI::App& app, std::string_view name,
                              std::string_view see_also) {
  if (argc < 2) {
    return false;
  }
  const std::string_view what = argv[1];
  if (what == "--man-page") {
    std::cout << man_page(app, name, std::string(name) + " " + std::string(kVersion), see_also);
    return true;
  }
  if (what == "--bash-completion") {
    std::cout << bash_completion(app, name);
    return true;
  }
  return false;
}

}  // namespace fbpf::common
