#include "core/io/pickle.h"

#include <gtest/gtest.h>

#include "core/io/io_test_util.h"

namespace host3r::core {
namespace {

using testing::throws_input_error;
using Kind = PickleNode::Kind;

std::vector<uint8_t> bytes_of(std::string_view s) { return std::vector<uint8_t>(s.begin(), s.end()); }

// pickle.dumps({'a': [1, -2, 3.5, True, None], 'b': (b'xy', 'z'), 'c': 2**40}, protocol=2), as
// CPython writes it (bytes go through _codecs.encode at protocol 2).
const std::vector<uint8_t> kDictPickle = {
    128, 2, 125, 113, 0, 40, 88, 1, 0, 0, 0, 97, 113, 1, 93, 113, 2, 40, 75, 1, 74, 254, 255, 255, 255, 71, 64,
    12, 0, 0, 0, 0, 0, 0, 136, 78, 101, 88, 1, 0, 0, 0, 98, 113, 3, 99, 95, 99, 111, 100, 101, 99, 115, 10, 101,
    110, 99, 111, 100, 101, 10, 113, 4, 88, 2, 0, 0, 0, 120, 121, 113, 5, 88, 6, 0, 0, 0, 108, 97, 116, 105, 110,
    49, 113, 6, 134, 113, 7, 82, 113, 8, 88, 1, 0, 0, 0, 122, 113, 9, 134, 113, 10, 88, 1, 0, 0, 0, 99, 113, 11,
    138, 6, 0, 0, 0, 0, 0, 1, 117, 46};

TEST(Pickle, ParsesBasicValues) {
  const auto root = unpickle(kDictPickle, "test");
  ASSERT_TRUE(root->is(Kind::kDict));
  const PickleNode* a = root->get("a");
  ASSERT_NE(a, nullptr);
  ASSERT_EQ(a->items.size(), 5u);
  EXPECT_EQ(a->items[0]->integer, 1);
  EXPECT_EQ(a->items[1]->integer, -2);
  EXPECT_EQ(a->items[2]->real, 3.5);
  EXPECT_TRUE(a->items[3]->boolean);
  EXPECT_TRUE(a->items[4]->is(Kind::kNone));
  const PickleNode* b = root->get("b");
  ASSERT_TRUE(b->is(Kind::kTuple));
  EXPECT_TRUE(b->items[0]->is(Kind::kBytes));
  EXPECT_EQ(b->items[0]->text, "xy");
  EXPECT_EQ(b->items[1]->text, "z");
  EXPECT_EQ(root->get("c")->integer, int64_t(1) << 40);
}

// Nesting a million lists deep, a dict that contains itself and a two-list cycle: errors
// while parsing (they crashed the recursive readers and destructors: issue of hostile inputs).
TEST(Pickle, DeepNestingAndCyclesRejected) {
  std::string deep = "\x80\x02";
  deep += std::string(1000000, ']');
  deep += std::string(999999, 'a');
  deep += ".";
  EXPECT_TRUE(throws_input_error([&] { unpickle(bytes_of(deep), "deep.pkl"); }, {"deep.pkl", "deeper than 1000"}));
  // Exactly kMaxPickleDepth levels parse.
  std::string ok = "\x80\x02";
  ok += std::string(kMaxPickleDepth + 1, ']');
  ok += std::string(kMaxPickleDepth, 'a');
  ok += ".";
  EXPECT_EQ(unpickle(bytes_of(ok), "ok.pkl")->depth, kMaxPickleDepth);
  // d = {}; d['k'] = d
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of(std::string("\x80\x02}q\x00U\x01kh\x00s.", 12)), "self.pkl"); },
                                 {"self.pkl", "dict that contains itself"}));
  // a = []; b = []; b.append(a); a.append(b)
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of(std::string("\x80\x02]q\x00]q\x01h\x00" "aa.", 13)), "cycle.pkl"); },
                                 {"cycle.pkl", "contains itself (through its children)"}));
}

TEST(Pickle, RejectsUnsafeAndBrokenPickles) {
  // pickle.dumps(os.system) style: GLOBAL 'posix system'.
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of("\x80\x02" "cposix\nsystem\nq\x00."), "evil.pkl"); },
                                 {"evil.pkl", "'posix.system'", "not an allowed global"}));
  EXPECT_TRUE(throws_input_error([] { unpickle(std::span<const uint8_t>(kDictPickle).first(40), "cut.pkl"); }, {"cut.pkl", "truncated"}));
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of("\x80\x02\xff."), "op.pkl"); }, {"op.pkl", "unsupported opcode 0xff"}));
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of("\x80\x02h\x05."), "memo.pkl"); }, {"memo.pkl", "memo key 5"}));
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of("\x80\x02" "a."), "under.pkl"); }, {"under.pkl", "stack underflow"}));
  EXPECT_TRUE(throws_input_error([] { unpickle(bytes_of("\x80\x09N."), "proto.pkl"); }, {"proto.pkl", "protocol 9"}));
}

}  // namespace
}  // namespace host3r::core
