// One rule for every reader: duplicate keys are errors (YAML, JSON, CSV metadata), parse
// failures name the file and line, and the CSV reader names the usual causes of a file that
// does not split (BOM, separators, CR-only line endings).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <string>

#include "smc/common/csv.h"
#include "smc/common/error.h"
#include "smc/common/strict_json.h"
#include "smc/common/strict_yaml.h"

namespace smc {
namespace {

template <typename F>
std::string message(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StrictYaml, ADuplicateKeyAnywhereIsRefusedWithBothLines) {
  EXPECT_EQ(message([] { load_yaml_strict("a: 1\nb: {x: 1, y: 2}\n", "f.yaml"); }), "");
  EXPECT_EQ(message([] { load_yaml_strict("a: 1\nb: 2\na: 3\n", "f.yaml"); }),
            "f.yaml:3: a: duplicate key (first given on line 1): give each key once");
  EXPECT_EQ(message([] {
              load_yaml_strict("jobs:\n  - name: a\n    robot: x\n    robot: y\n", "b.yaml");
            }),
            "b.yaml:4: jobs[0].robot: duplicate key (first given on line 3): give each key once");
  EXPECT_NE(
      message([] { load_yaml_strict("g: {kp: 1, kp: 2}\n", "g.yaml"); }).find("g.kp: duplicate"),
      std::string::npos);
  EXPECT_NE(message([] { load_yaml_strict("a: [1, 2\n", "m.yaml"); }).find("m.yaml:"),
            std::string::npos);
}

TEST(StrictYaml, NestedAliasesThatExpandBeyondAMillionNodesAreRefused) {
  // Nine levels of ten aliases: 10^9 nodes when walked.
  std::string doc = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    const std::string p = fmt::format("*l{}", i - 1);
    doc += fmt::format("l{0}: &l{0} [{1}", i, p);
    for (int k = 1; k < 10; ++k) doc += fmt::format(", {}", p);
    doc += "]\n";
  }
  EXPECT_NE(
      message([&] { load_yaml_strict(doc, "bomb.yaml"); }).find("more than 1,000,000 YAML nodes"),
      std::string::npos);
}

TEST(StrictYaml, AnAliasInsideItsOwnAnchorIsRefusedNotWalkedForever) {
  // Found by fuzz_batch_yaml (a stack overflow): yaml-cpp builds the cycle.
  EXPECT_NE(message([] {
              load_yaml_strict("a: &x\n  b: *x\n", "cycle.yaml");
            }).find("nested more than 64 levels deep"),
            std::string::npos);
}

TEST(StrictJson, DuplicatesAndOverflowsAreInputErrors) {
  EXPECT_EQ(parse_json_strict(R"({"a": 1, "b": {"a": 2}})", "x.json")["b"]["a"], 2);
  EXPECT_EQ(message([] { parse_json_strict(R"({"a": 1, "a": 2})", "x.json"); }),
            "x.json: duplicate key 'a' in one object: give each key once");
  EXPECT_NE(message([] { parse_json_strict("{\"a\":\n 1e400}", "x.json"); }).find("x.json"),
            std::string::npos);
  EXPECT_NE(message([] {
              parse_json_strict("{\"a\":\n [1,}", "x.json");
            }).find("x.json:2: malformed JSON"),
            std::string::npos);
}

TEST(StrictCsv, TheUsualCausesAreNamed) {
  const std::string body = "t,q\n0,1\n0.5,2\n";
  EXPECT_EQ(parse_csv("\xEF\xBB\xBF" + body, "b.csv").columns[0], "t");  // BOM skipped
  EXPECT_EQ(parse_csv("t,q\r\n0,1\r\n", "b.csv").rows.size(), 1u);       // CRLF read
  // A BOM anywhere else (found by fuzz_csv: it broke the write-read round trip).
  EXPECT_NE(message([] {
              parse_csv("# note\n\xEF\xBB\xBFt,q\n0,1\n", "j.csv");
            }).find("j.csv:2: a UTF-8 byte-order mark inside the file"),
            std::string::npos);
  EXPECT_EQ(message([] { parse_csv("t,q\r0,1\r0.5,2\r", "c.csv"); }),
            "c.csv:1: CR-only line endings (classic Mac): convert the file to LF or CRLF");
  EXPECT_NE(message([] { parse_csv("t;q\n0;1\n", "s.csv"); }).find("semicolon-separated"),
            std::string::npos);
  EXPECT_NE(message([] { parse_csv("t,q\n0,1\n0,5;2\n", "s.csv"); }).find("s.csv:3:"),
            std::string::npos);
  EXPECT_NE(message([] { parse_csv("t\tq\n0\t1\n", "tab.csv"); }).find("tab-separated"),
            std::string::npos);
  EXPECT_EQ(message([] { parse_csv("# kp: 1\n# kp: 2\nt\n0\n", "m.csv"); }),
            "m.csv:2: # kp: duplicate metadata key (first given on line 1): give each key once");
  // A huge cell is cut in the message.
  const std::string cell(10'000'000, 'x');
  const std::string why = message([&] { parse_csv("t\n" + cell + "\n", "big.csv"); });
  EXPECT_LT(why.size(), 200u);
  EXPECT_NE(why.find("(10000000 characters)"), std::string::npos);
}

TEST(StrictCsv, AHeaderOfManyColumnsIsReadAndIndexed) {
  // 200,000 columns: a quadratic duplicate check would take minutes; this takes milliseconds.
  std::string header, row;
  for (int i = 0; i < 200'000; ++i) {
    header += fmt::format("{}c{}", i ? "," : "", i);
    row += i ? ",0" : "0";
  }
  const CsvTable t = parse_csv(header + "\n" + row + "\n", "wide.csv");
  EXPECT_EQ(t.columns.size(), 200'000u);
  EXPECT_EQ(t.column_index("c199999"), 199'999);
  EXPECT_EQ(t.column_index("nope"), -1);
  EXPECT_NE(message([&] {
              parse_csv(header + ",c7\n", "dup.csv");
            }).find("dup.csv:1: c7: duplicate column"),
            std::string::npos);
}

}  // namespace
}  // namespace smc
