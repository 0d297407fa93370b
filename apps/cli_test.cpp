// The programs' option parser (apps/cli.hpp) on a table of the test's own:
// every kind of option read, every usage error with the option it names,
// --help written from the table, --version the project's version.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <sphereocc/metrics/protocol.hpp>

#include "cli.hpp"

namespace {

using namespace sphereocc;

cli::tool test_tool() {
  return {.name = "paint",
          .summary = "Paints a wall.",
          .commands = {{.options = {cli::text("--out", "FILE", "where the picture goes").required(),
                                    cli::whole("--coats", "N", "coats of paint", 1, 9, "2"),
                                    cli::number("--gloss", "G", "the gloss", "0.5", 0, 1),
                                    cli::number("--width", "M", "the wall's width in metres", "", 0,
                                                std::numeric_limits<double>::infinity(), true),
                                    cli::number("--tilt", "DEG", "any angle"),
                                    cli::choice<protocol>("--protocol", "the protocol", protocol::occ3d),
                                    cli::choice("--finish", "the finish", {"matt", "satin"}),
                                    cli::list("--mask", "M", "a masked area"),
                                    cli::flag("--dry", "only say what would be done"), cli::threads_option()},
                        .notes = "Walls are painted from the top."},
                       {.name = "wash",
                        .summary = "Washes a wall.",
                        .options = {cli::flag("--hot", "use hot water")},
                        .positional = "WALL",
                        .positional_what = "wall to wash"}}};
}

const cli::tool& tool() {
  static const cli::tool t = test_tool();
  return t;
}

cli::parse_result parse(std::vector<std::string> args) { return cli::parse_arguments(tool(), args); }

// Returns: the usage error's message for args; fails the test when there is none.
std::string problem(std::vector<std::string> args) {
  try {
    parse(std::move(args));
  } catch (const cli::usage_error& e) {
    return e.what();
  }
  FAIL("no usage error");
  return {};
}

}  // namespace

TEST_CASE("cli: every kind of option is read, defaults fill the rest", "[cli]") {
  const auto r = parse({"--out", "a.png", "--coats=3", "--protocol", "surroundocc", "--mask", "m1", "--dry",
                        "--mask=m2", "--tilt", "-12.5", "--width", "1e1"});
  REQUIRE(!r.reply);
  const cli::arguments& a = r.args;
  CHECK(a.command_name().empty());
  CHECK(a.text("--out") == "a.png");
  CHECK(a.whole("--coats") == 3);
  CHECK(a.number("--gloss") == 0.5);
  CHECK(a.number("--tilt") == -12.5);
  CHECK(a.number("--width") == 10);
  CHECK(a.choice<protocol>("--protocol") == protocol::surroundocc);
  CHECK(a.all("--mask") == std::vector<std::string>{"m1", "m2"});
  CHECK(a.has("--dry"));
  CHECK(!a.has("--finish"));
  CHECK(a.text("--finish").empty());
  CHECK(cli::threads_of(a) == default_thread_count());
  CHECK_THROWS_AS(a.has("--nope"), std::logic_error);
  CHECK_THROWS_AS(a.whole("--finish"), std::logic_error);

  const auto d = parse({"--out", "b", "--threads", "3"});
  CHECK(d.args.whole("--coats") == 2);
  CHECK(d.args.choice<protocol>("--protocol") == protocol::occ3d);
  CHECK(d.args.all("--mask").empty());
  CHECK(cli::threads_of(d.args) == 3);

  const auto w = parse({"wash", "--hot", "east", "west"});
  CHECK(w.args.command_name() == "wash");
  CHECK(w.args.has("--hot"));
  CHECK(w.args.takes("--hot"));
  CHECK(!w.args.takes("--coats"));
  CHECK(w.args.positionals() == std::vector<std::string>{"east", "west"});
}

TEST_CASE("cli: every usage error names the option", "[cli]") {
  using P = std::vector<std::string>;
  CHECK(problem({}) == "--out is required");
  CHECK(problem({"--out"}) == "--out needs a value");
  CHECK(problem({"--out", "--dry"}) == "--out needs a value");
  CHECK(problem({"--out", "a", "--out", "b"}) == "--out is given twice");
  CHECK(problem({"--out", "a", "--dry", "--dry"}) == "--dry is given twice");
  CHECK(problem({"--out", "a", "--dry=yes"}) == "--dry takes no value");
  CHECK(problem({"--out", "a", "--bogus"}) == "unknown argument --bogus");
  CHECK(problem({"--out", "a", "-x"}) == "unknown argument -x");
  CHECK(problem({"--out", "a", "stray"}) == "unexpected argument 'stray'");
  CHECK(problem({"wash", "--dry", "w"}) == "unknown argument --dry of wash");
  CHECK(problem({"wash", "--hot"}) == "wash needs at least one wall to wash");
  for (const char* v : {"0", "10", "-1", "+2", "2x", "", " 2", "1e0", "18446744073709551617"}) {
    INFO(v);
    CHECK(problem(P{"--out", "a", "--coats", v}) ==
          "--coats needs a whole number in [1, 9], got '" + std::string(v) + "'");
  }
  for (const char* v : {"nan", "NaN", "inf", "-inf", "1e999", "1.5", "-0.1", "0.5x", ""}) {
    INFO(v);
    CHECK(problem(P{"--out", "a", "--gloss", v}) == "--gloss needs a number in [0, 1], got '" + std::string(v) + "'");
  }
  CHECK(problem({"--out", "a", "--width", "0"}) == "--width needs a number > 0, got '0'");
  CHECK(problem({"--out", "a", "--tilt", "inf"}) == "--tilt needs a finite number, got 'inf'");
  CHECK(problem({"--out", "a", "--protocol", "OCC3D"}) == "--protocol needs surroundocc or occ3d, got 'OCC3D'");
  CHECK(problem({"--out", "a", "--finish", "gloss"}) == "--finish needs matt or satin, got 'gloss'");
  CHECK(problem({"--out", "a", "--threads", "0"}) ==
        "--threads needs a whole number in [1, " + std::to_string(thread_pool::max_threads) + "], got '0'");
  // The sub-command word and the names of the commands in the messages.
  cli::tool t = test_tool();
  t.commands.erase(t.commands.begin());
  t.command_word = "operation";
  CHECK_THROWS_WITH(cli::parse_arguments(t, {}), "needs an operation: wash");
  CHECK_THROWS_WITH(cli::parse_arguments(t, {"scrub"}), "unknown operation 'scrub' (wash)");
}

TEST_CASE("cli: --shard k/n is read strictly", "[cli]") {
  CHECK(!cli::parse_shard("0/3"));
  CHECK(!cli::parse_shard("4/3"));
  CHECK(!cli::parse_shard("1/1000001"));
  CHECK(!cli::parse_shard("1/4294967297"));
  CHECK(!cli::parse_shard("1/"));
  CHECK(!cli::parse_shard("/2"));
  CHECK(!cli::parse_shard("x"));
  const auto s = cli::parse_shard("2/3");
  REQUIRE(s);
  CHECK((s->k == 2 && s->n == 3));
  const std::vector<int> all{0, 1, 2, 3, 4, 5, 6};
  CHECK(cli::shard_slice(all, {1, 3}) == std::vector<int>{0, 1});
  CHECK(cli::shard_slice(all, {3, 3}) == std::vector<int>{4, 5, 6});
  CHECK(cli::parse_pair("1.5,-2") == std::array<double, 2>{1.5, -2});
  CHECK(!cli::parse_pair("1.5"));
  CHECK(!cli::parse_pair("nan,2"));
}

TEST_CASE("cli: --help is written from the table", "[cli]") {
  const auto r = parse({"--help"});
  REQUIRE(r.reply);
  const std::string& help = *r.reply;
  INFO(help);
  CHECK(help.starts_with("usage: paint --out FILE [--coats N] [--gloss G]"));
  CHECK(help.find("       paint wash [--hot] WALL...") != std::string::npos);
  for (const cli::option& o : tool().commands[0].options) {
    INFO(o.name);
    CHECK(std::regex_search(help, std::regex("\n  " + o.name + "( [^ ]+)? +" + o.help.substr(0, 8))));
  }
  CHECK(help.find("coats of paint; a whole number in [1, 9] (default 2)") != std::string::npos);
  CHECK(help.find("where the picture goes (required)") != std::string::npos);
  CHECK(help.find("--protocol surroundocc|occ3d") != std::string::npos);
  CHECK(help.find("a masked area; repeatable") != std::string::npos);
  CHECK(help.find("Walls are painted from the top.") != std::string::npos);
  CHECK(help.find("--version") != std::string::npos);
  const auto h = parse({"wash", "--help"});
  REQUIRE(h.reply);
  CHECK(h.reply->starts_with("usage: paint wash [--hot] WALL...\n\nWashes a wall.\n"));
  CHECK(h.reply->find("--coats") == std::string::npos);
  // --help wins over the errors of the rest of the line.
  CHECK(parse({"--bogus", "--help"}).reply == help);
  CHECK(parse({"--out", "a", "--help", "--bogus"}).reply == help);
}

TEST_CASE("cli: --version is the project's version", "[cli]") {
  std::ifstream cmake(SPHEREOCC_SOURCE_DIR "/CMakeLists.txt");
  const std::string text((std::istreambuf_iterator<char>(cmake)), std::istreambuf_iterator<char>());
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex(R"(project\(sphereocc VERSION ([0-9.]+))")));
  const auto r = parse({"--version"});
  REQUIRE(r.reply);
  CHECK(*r.reply == "paint (sphereocc) " + m[1].str() + "\n");
  CHECK(parse({"wash", "--version"}).reply == r.reply);
}
