#include "panohead/cli.hpp"

#include <gtest/gtest.h>

#include <sstream>

using panohead::cli::Parser;
using panohead::cli::UsageError;

TEST(Cli, ParsesOptionsFlagsAndPositionals) {
  Parser p("prog", "summary");
  p.option("config", "FILE", "config").option("can", "IF", "iface", "vcan0").flag("verbose", "more");
  const char* argv[] = {"prog", "run", "--config", "a.yaml", "--verbose", "--can=vcan1", "extra"};
  p.parse(7, argv);
  EXPECT_EQ(p.value("config"), "a.yaml");
  EXPECT_EQ(p.value("can"), "vcan1");
  EXPECT_TRUE(p.is_set("verbose"));
  EXPECT_EQ(p.positionals(), (std::vector<std::string>{"run", "extra"}));
}

TEST(Cli, DefaultsHelpAndVersion) {
  Parser p("prog", "summary");
  p.option("can", "IF", "iface", "vcan0");
  const char* argv[] = {"prog", "--help", "--version"};
  p.parse(3, argv);
  EXPECT_TRUE(p.help_requested());
  EXPECT_TRUE(p.version_requested());
  EXPECT_EQ(p.value("can"), "vcan0");
  std::ostringstream out;
  p.print_help(out);
  EXPECT_NE(out.str().find("--can IF"), std::string::npos);
  EXPECT_NE(out.str().find("(default: vcan0)"), std::string::npos);
}

TEST(Cli, UnknownOptionAndMissingValueAreErrors) {
  Parser p("prog", "summary");
  p.option("config", "FILE", "config");
  const char* bad[] = {"prog", "--confg", "x"};
  EXPECT_THROW(p.parse(3, bad), UsageError);
  Parser q("prog", "summary");
  q.option("config", "FILE", "config");
  const char* missing[] = {"prog", "--config"};
  EXPECT_THROW(q.parse(2, missing), UsageError);
}

TEST(Cli, AnswersHelpOrVersionForTheProgramsFirstWord) {
  Parser help("vision_pc run", "summary");
  const char* h[] = {"x", "--help"};
  help.parse(2, h);
  std::ostringstream out;
  EXPECT_TRUE(help.answer_help_or_version(out));
  EXPECT_NE(out.str().find("usage: vision_pc run"), std::string::npos);

  Parser version("vision_pc run", "summary");
  const char* v[] = {"x", "--version"};
  version.parse(2, v);
  std::ostringstream vout;
  EXPECT_TRUE(version.answer_help_or_version(vout));
  EXPECT_EQ(vout.str().rfind("vision_pc ", 0), 0u) << vout.str();
  EXPECT_EQ(vout.str().find("run"), std::string::npos) << vout.str();

  Parser neither("prog", "summary");
  const char* n[] = {"x"};
  neither.parse(1, n);
  std::ostringstream nout;
  EXPECT_FALSE(neither.answer_help_or_version(nout));
  EXPECT_TRUE(nout.str().empty());
}

TEST(Cli, IntegerIsBoundedAndWhole) {
  Parser p("prog", "summary");
  p.option("n", "N", "count").option("d", "N", "domain", "7").option("missing", "N", "unset");
  const char* argv[] = {"prog", "--n", "42"};
  p.parse(3, argv);
  EXPECT_EQ(p.integer("n", 0, 100), 42);
  EXPECT_EQ(p.integer("d", 0, 232), 7);  // the fallback counts as the value
  EXPECT_THROW(p.integer("n", 0, 41), UsageError);
  EXPECT_THROW(p.integer("n", 43, 100), UsageError);
  EXPECT_THROW(p.integer("missing", 0, 1), UsageError);
  for (const char* text : {"4x", "", "1e3", "0x10", "99999999999999999999", " 5"}) {
    Parser q("prog", "summary");
    q.option("n", "N", "count");
    const char* a[] = {"prog", "--n", text};
    q.parse(3, a);
    try {
      q.integer("n", -1000, 1000);
      ADD_FAILURE() << "accepted '" << text << "'";
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("--n '"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("[-1000, 1000]"), std::string::npos) << e.what();
    }
  }
}
