// The language layer: text checks and spelling correction, the hashed
// encoder (determinism, order sensitivity), the prototypical InfoNCE loss
// (hand-worked value, gradient check), demonstrations and their prototypes,
// the corpus generator and its split, the bundled aligner (routes, reversed
// connectors, one-door instructions, rejections, held-out accuracy,
// checkpoint round trip), a fuzz test over random bytes, route-specific
// episodes, the planner's one-door lateral target, and `slgp match`.
#include <cmath>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/route_episodes.h"
#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/colordoor.h"
#include "slgp/render/assets.h"
#include "language_test_util.h"
#include "test_util.h"

namespace slgp::language {
namespace {

namespace cd = colordoor;
const maze::Maze& kColorDoor = maze::bundled_colordoor();
using test::run_slgp;
using test::TempDir;

// Held-out instruction→route accuracy the bundled aligner must reach (it
// measures 100%; the bound leaves room for a retrained aligner's noise).
constexpr double kHeldOutAccuracyBound = 0.98;
// Prototypes are means of crossings through door centres (jitter ±0.5).
constexpr float kPrototypeTolerance = 0.3f;
// Buckets and signs of two feature strings under the default encoder
// configuration, recorded once: a change here breaks every trained aligner.
constexpr int kGreenIndex = 1525, kSkeletonIndex = 377;
constexpr float kGreenSign = -1, kSkeletonSign = -1;

const Lexicon& lexicon() {
  static const Lexicon lexicon = Lexicon::load_file(render::find_asset("language/lexicon.json").string());
  return lexicon;
}

const Corpus& corpus() {
  static const Corpus corpus = load_corpus(render::find_asset("language/templates.txt").parent_path().string());
  return corpus;
}

Aligner& bundled() {
  static Aligner aligner = Aligner::load_file(render::find_asset("models/lang/aligner.ckpt").string());
  return aligner;
}

int route(const char* a, const char* b) { return cd::route_id(*cd::parse_color(a), *cd::parse_color(b)); }

// ---------------------------------------------------------------- text

TEST(Text, Utf8Validation) {
  EXPECT_FALSE(find_invalid_utf8("go through the green door"));
  EXPECT_FALSE(find_invalid_utf8("gr\xC3\xBCn \xE2\x80\x94 \xF0\x9F\x9A\xAA"));  // ü, em dash, door emoji
  EXPECT_EQ(find_invalid_utf8("ab\xFF"), 2u);
  EXPECT_EQ(find_invalid_utf8("\xC0\xAF"), 0u);          // overlong '/'
  EXPECT_EQ(find_invalid_utf8("x\xED\xA0\x80"), 1u);     // a surrogate
  EXPECT_EQ(find_invalid_utf8("\xF4\x90\x80\x80"), 0u);  // above U+10FFFF
  EXPECT_EQ(find_invalid_utf8("\xE2\x80"), 0u);          // truncated
}

TEST(Text, EditDistanceByHand) {
  EXPECT_EQ(edit_distance("green", "green", 2), 0);
  EXPECT_EQ(edit_distance("gren", "green", 2), 1);  // insertion
  EXPECT_EQ(edit_distance("bleu", "blue", 2), 1);   // transposition
  EXPECT_EQ(edit_distance("rad", "red", 2), 1);     // substitution
  EXPECT_EQ(edit_distance("kitten", "sitting", 5), 3);
  EXPECT_EQ(edit_distance("a", "abcdef", 2), 3);  // beyond the limit: limit + 1
}

TEST(Text, SpellingCorrection) {
  EXPECT_EQ(correct_spelling("gren", lexicon()), "green");
  EXPECT_EQ(correct_spelling("bleu", lexicon()), "blue");
  EXPECT_EQ(correct_spelling("rde", lexicon()), "red");
  EXPECT_EQ(correct_spelling("thne", lexicon()), "then");
  EXPECT_FALSE(correct_spelling("green", lexicon()));  // already known
  EXPECT_FALSE(correct_spelling("rd", lexicon()));     // too short to correct
  EXPECT_FALSE(correct_spelling("xqzvw", lexicon()));  // nothing near
}

TEST(Text, TokensPhrasesAndCorrections) {
  const Analysis a = analyze_instruction("  Go through the GREN door, AFTR THAT the blue gate!  ", lexicon());
  ASSERT_EQ(a.rejection, Rejection::kNone) << a.reason;
  std::vector<std::string> tokens;
  for (const Token& t : a.tokens) tokens.push_back(t.text);
  EXPECT_EQ(tokens,
            (std::vector<std::string>{"go", "through", "the", "green", "door", "after_that", "the", "blue", "gate"}));
  EXPECT_EQ(a.colors, (std::vector<int>{0, 1}));
  EXPECT_EQ(a.door_mentions, 2);
  EXPECT_EQ(a.corrections.size(), 2u);
}

struct RejectionCase {
  std::string text;
  Rejection expected;
};

TEST(Text, LexicalRejections) {
  const std::vector<RejectionCase> cases = {
      {"", Rejection::kEmpty},
      {" \t\n ", Rejection::kEmpty},
      {"!!! ... ???", Rejection::kEmpty},
      {std::string(1 << 20, 'g'), Rejection::kTooLong},
      {"go through the \xFF door", Rejection::kInvalidUtf8},
      {"green\x07 then blue", Rejection::kControlCharacter},
      {std::string("green then blue\0", 16), Rejection::kControlCharacter},
      {"asdf qwer zxcv", Rejection::kGibberish},
      {"green qwfp xzkv jjjq", Rejection::kGibberish},
      {"go through the purple door then the blue door", Rejection::kUnknownColor},
      {"yellow", Rejection::kUnknownColor},
      {"don't take the red door", Rejection::kNegation},
      {"take the blue door instead of the red door", Rejection::kNegation},
      {"go through the door then the other door", Rejection::kNoDoor},
      {"go to the goal", Rejection::kNoDoor},
      {"green then blue then red", Rejection::kTooManyDoors},
      {"go through the green door then the blue door and the red door", Rejection::kTooManyDoors},
      {"go through the green door then the grün door", Rejection::kColorlessDoor},
  };
  for (const RejectionCase& c : cases) {
    const Analysis a = analyze_instruction(c.text, lexicon());
    EXPECT_EQ(rejection_code(a.rejection), rejection_code(c.expected)) << printable_text(c.text) << ": " << a.reason;
    EXPECT_FALSE(a.reason.empty());
  }
}

TEST(Text, PrintableTextEscapesBadBytes) {
  EXPECT_EQ(printable_text("green\x01"), "green\\x01");
  EXPECT_EQ(printable_text("a\xFF"
                           "b"),
            "a\\xFFb");
  EXPECT_EQ(printable_text("gr\xC3\xBCn"), "gr\xC3\xBCn");
  EXPECT_NE(printable_text(std::string(5000, 'a')).find("5000 bytes"), std::string::npos);
}

// ---------------------------------------------------------------- encoder

TEST(Encoder, DeterministicHashAcrossRunsAndPlatforms) {
  // XXH3 of the feature string with the fixed seed: these values must never
  // change, or every bundled aligner breaks.
  const EncoderConfig config;
  const HashedFeature f = hash_feature("w:green", config);
  const HashedFeature g = hash_feature("ks:green then blue", config);
  // Two features land in different buckets of the configured range (a hash
  // that ignored its input, or overflowed the range, fails here).
  EXPECT_NE(f.index, g.index);
  for (const HashedFeature& h : {f, g}) {
    EXPECT_GE(h.index, 0);
    EXPECT_LT(h.index, config.dimension);
    EXPECT_TRUE(h.sign == 1.0f || h.sign == -1.0f);
  }
  std::vector<int> indices = {f.index, g.index};
  std::vector<float> signs = {f.sign, g.sign};
  // Recorded from this build; the CLI test below also compares two processes.
  EXPECT_EQ(indices, (std::vector<int>{kGreenIndex, kSkeletonIndex}));
  EXPECT_EQ(signs, (std::vector<float>{kGreenSign, kSkeletonSign}));
}

TEST(Encoder, UnitNormAndSurfaceInvariance) {
  const HashedEncoder encoder(EncoderConfig{}, lexicon());
  const Eigen::VectorXf a = encoder.encode("go through the green door then the blue door");
  const Eigen::VectorXf b = encoder.encode("  GO THROUGH THE GREEN DOOR,   then the blue door!  ");
  EXPECT_NEAR(a.norm(), 1.0f, 1e-6f);
  EXPECT_EQ(a, b) << "case, punctuation and spacing must not change the features";
  EXPECT_EQ(encoder.encode("go through the gren door then the bleu door"), a) << "corrected typos";
  EXPECT_EQ(encoder.encode("").norm(), 0.0f);
}

TEST(Encoder, WordOrderChangesTheFeatures) {
  const HashedEncoder encoder(EncoderConfig{}, lexicon());
  const Eigen::VectorXf forward = encoder.encode("green then blue");
  const Eigen::VectorXf backward = encoder.encode("blue then green");
  EXPECT_GT((forward - backward).norm(), 0.5f);
  // A plain bag of words could not tell them apart: same words, same counts.
  const Analysis a = encoder.analyze("green then blue"), b = encoder.analyze("blue then green");
  std::multiset<std::string> wa, wb;
  for (const auto& t : a.tokens) wa.insert(t.text);
  for (const auto& t : b.tokens) wb.insert(t.text);
  EXPECT_EQ(wa, wb);
}

// ---------------------------------------------------------------- losses

TEST(Losses, InfoNceValueByHand) {
  // d = 1, prototypes at 0 and 2, μ = 0.5, target 0, τ = 1:
  // logits −0.25 and −2.25; loss = 0.25 + log(e^−0.25 + e^−2.25).
  nn::Matrix mu(1, 1), prototypes(1, 2), grad(1, 1);
  mu << 0.5f;
  prototypes << 0.0f, 2.0f;
  const float loss = prototypical_infonce_loss(grad, mu, prototypes, {0}, 1.0f);
  EXPECT_NEAR(loss, 0.25 + std::log(std::exp(-0.25) + std::exp(-2.25)), 1e-6);
  const double p1 = std::exp(-2.25) / (std::exp(-0.25) + std::exp(-2.25));
  EXPECT_NEAR(grad(0, 0), 2.0 * (p1 * 2.0 - 0.0), 1e-5);
}

TEST(Losses, InfoNceAndAnchorGradients) {
  Rng rng(3);
  nn::Matrix mu(2, 5), prototypes(2, 9);
  for (int r = 0; r < 9; ++r) prototypes.col(r) << 3.5f + 6.0f * (r / 3), 3.5f + 6.0f * (r % 3);
  for (Eigen::Index i = 0; i < mu.size(); ++i) mu.data()[i] = rng.uniform(2.0f, 17.0f);
  const std::vector<int> target = {0, 4, 8, 2, 6};
  for (int which = 0; which < 2; ++which) {
    auto loss = [&](nn::MatrixRef g, const nn::ConstMatrixRef& m) {
      return which == 0 ? prototypical_infonce_loss(g, m, prototypes, target, 4.0f)
                        : prototype_anchor_loss(g, m, prototypes, target);
    };
    nn::Matrix grad(2, 5), scratch(2, 5);
    loss(grad, mu);
    for (Eigen::Index i = 0; i < mu.size(); ++i) {
      const float h = 1e-2f;
      nn::Matrix plus = mu, minus = mu;
      plus.data()[i] += h;
      minus.data()[i] -= h;
      const double numeric = (static_cast<double>(loss(scratch, plus)) - loss(scratch, minus)) / (2 * h);
      EXPECT_NEAR(grad.data()[i], numeric, 2e-3 * std::max(1.0, std::abs(numeric))) << "loss " << which << " i " << i;
    }
  }
}

// ---------------------------------------------------------------- demonstrations

TEST(Demonstrations, EveryRouteIsDemonstratedAndCentredOnItsDoors) {
  const auto demos = make_demonstrations({.per_route = 6}, 11, kColorDoor);
  ASSERT_EQ(demos.size(), 54u);
  for (const Demonstration& d : demos) EXPECT_EQ(d.route_taken, d.route);
  const Prototypes p = route_prototypes(demos, kColorDoor);
  EXPECT_EQ(p.discarded, 0);
  for (int r = 0; r < cd::kNumRoutes; ++r) {
    EXPECT_NEAR(p.centroids(0, r), cd::door_with_color(cd::Wall::kA, cd::route_color_a(r)).x_center,
                kPrototypeTolerance);
    EXPECT_NEAR(p.centroids(1, r), cd::door_with_color(cd::Wall::kB, cd::route_color_b(r)).x_center,
                kPrototypeTolerance);
  }
}

TEST(Demonstrations, SignatureIsTheLastUpwardCrossing) {
  // Up through x = 4 at wall A, back down, up again at x = 3; up at x = 15 at wall B.
  const std::vector<cd::State> path = {{4, 6, 0, 0},    {4, 7, 0, 0},   {3, 6.4f, 0, 0},
                                       {3, 6.6f, 0, 0}, {15, 12, 0, 0}, {15, 13, 0, 0}};
  const auto s = position_signature(path, kColorDoor);
  EXPECT_FLOAT_EQ(s[0], 3.0f);
  EXPECT_FLOAT_EQ(s[1], 15.0f);
  EXPECT_TRUE(std::isnan(position_signature({{4, 3, 0, 0}, {4, 4, 0, 0}}, kColorDoor)[0]));
}

// ---------------------------------------------------------------- corpus

TEST(Corpus, EnoughTemplatesInBothSplits) {
  EXPECT_GE(corpus().templates.size(), 40u);
  EXPECT_GE(corpus().count(Split::kHeldOut), 8);
  std::set<std::string> train_families, heldout_families;
  for (const Template& t : corpus().templates) {
    (t.split == Split::kTrain ? train_families : heldout_families).insert(t.family);
  }
  EXPECT_EQ(train_families, heldout_families) << "every family is held out in some template";
}

TEST(Corpus, EveryGeneratedWordIsKnown) {
  for (Split split : {Split::kTrain, Split::kHeldOut}) {
    for (const Instruction& in : generate_instructions(corpus(), split, 2, {.typo_probability = 0}, lexicon(), 5, kColorDoor)) {
      const Analysis a = analyze_instruction(in.text, lexicon());
      EXPECT_EQ(a.rejection, Rejection::kNone) << in.text << ": " << a.reason;
      EXPECT_TRUE(a.unknown_words.empty()) << in.text;
      EXPECT_EQ(static_cast<int>(a.colors.size()), in.one_door ? 1 : 2) << in.text;
    }
  }
}

TEST(Corpus, SplitIsByTemplate) {
  std::set<int> train_ids, heldout_ids;
  for (const auto& in : generate_instructions(corpus(), Split::kTrain, 1, {}, lexicon(), 1, kColorDoor))
    train_ids.insert(in.template_id);
  for (const auto& in : generate_instructions(corpus(), Split::kHeldOut, 1, {}, lexicon(), 1, kColorDoor)) {
    heldout_ids.insert(in.template_id);
  }
  for (int id : heldout_ids) EXPECT_FALSE(train_ids.contains(id));
  int usable = 0;  // held-out templates ColorDoor uses: two walls or one
  for (const Template& t : corpus().templates) {
    usable += t.split == Split::kHeldOut && (t.whole_route(2) || t.one_door(2));
  }
  EXPECT_EQ(static_cast<int>(heldout_ids.size()), usable);
}

TEST(Corpus, TyposAreUndoneByTheCorrector) {
  Rng rng(9);
  int made = 0;
  for (const char* word : {"green", "blue", "red", "through", "door", "then", "after", "second"}) {
    for (int k = 0; k < 20; ++k) {
      const auto typo = make_typo(word, lexicon(), rng);
      if (!typo) continue;
      ++made;
      EXPECT_NE(*typo, word);
      EXPECT_EQ(correct_spelling(*typo, lexicon()), word) << *typo;
    }
  }
  EXPECT_GT(made, 100);
}

TEST(Corpus, MalformedTemplatesAreClearErrors) {
  const nlohmann::json vocabulary = {{"door", {"door"}}};
  EXPECT_THROW(parse_corpus("train | f | {A} {nope}\n", vocabulary), Error);
  EXPECT_THROW(parse_corpus("train | f | the {door}\n", vocabulary), Error);
  EXPECT_THROW(parse_corpus("maybe | f | {A} {door}\n", vocabulary), Error);
  EXPECT_THROW(parse_corpus("train {A} {door}\n", vocabulary), Error);
  EXPECT_NO_THROW(parse_corpus("# comment\ntrain | f | {A} {door}\n", vocabulary));
}

// ---------------------------------------------------------------- the bundled aligner

TEST(Aligner, WordOrderDecidesTheRoute) {
  Aligner& a = bundled();
  EXPECT_EQ(a.match("green then blue").routes, std::vector<int>{route("green", "blue")});
  EXPECT_EQ(a.match("blue then green").routes, std::vector<int>{route("blue", "green")});
  EXPECT_EQ(a.match("go through the red door then the green door").routes, std::vector<int>{route("red", "green")});
  EXPECT_EQ(a.match("go through the green door then the red door").routes, std::vector<int>{route("green", "red")});
  EXPECT_EQ(a.match("take the blue gate and then the blue doorway").routes, std::vector<int>{route("blue", "blue")});
}

TEST(Aligner, ReversedConnectors) {
  Aligner& a = bundled();
  EXPECT_EQ(a.match("the blue door after the green door").routes, std::vector<int>{route("green", "blue")});
  EXPECT_EQ(a.match("before the red door take the blue door").routes, std::vector<int>{route("blue", "red")});
  EXPECT_EQ(a.match("take the red door before the green door").routes, std::vector<int>{route("red", "green")});
  EXPECT_EQ(a.match("after the red gate, use the blue gate").routes, std::vector<int>{route("red", "blue")});
  EXPECT_EQ(a.match("first the blue door, second the green door").routes, std::vector<int>{route("blue", "green")});
}

TEST(Aligner, OneDoorConstrainsWallAOnly) {
  const Match m = bundled().match("take the red gate");
  ASSERT_TRUE(m.accepted) << m.reason;
  EXPECT_TRUE(m.one_door);
  EXPECT_EQ(m.routes, (std::vector<int>{6, 7, 8}));
  ASSERT_TRUE(m.lateral_targets);
  EXPECT_NEAR((*m.lateral_targets)[0], 15.5f, kPrototypeTolerance);
  EXPECT_TRUE(std::isnan((*m.lateral_targets)[1]));
}

TEST(Aligner, LateralTargetsAreTheMatchedPrototype) {
  Aligner& a = bundled();
  const Match m = a.match("go through the blue door then the red door");
  ASSERT_TRUE(m.accepted);
  const int r = route("blue", "red");
  EXPECT_EQ((*m.lateral_targets)[0], a.centroids()(0, r));
  EXPECT_EQ((*m.lateral_targets)[1], a.centroids()(1, r));
  float total = 0;
  for (const RouteScore& s : m.scores) total += s.probability;
  EXPECT_NEAR(total, 1.0f, 1e-5f);
  EXPECT_EQ(m.scores.size(), 9u);
}

TEST(Aligner, RejectionsAreNeverSilentlyMapped) {
  Aligner& a = bundled();
  for (const char* text : {"go through the purple door then the blue door", "green then blue then red", "take the door",
                           "asdf qwer zxcv", "avoid the green, the blue and the red doors", ""}) {
    const Match m = a.match(text);
    EXPECT_FALSE(m.accepted) << text;
    EXPECT_FALSE(m.lateral_targets) << text;
    EXPECT_TRUE(m.routes.empty()) << text;
    EXPECT_FALSE(m.reason.empty()) << text;
  }
  // Every generated negative is rejected for the reason it was made for.
  const MatchMetrics negatives = evaluate_rejections(a, negative_instructions(corpus(), lexicon(), 20, 77, kColorDoor));
  EXPECT_EQ(negatives.wrong, 0);
  EXPECT_EQ(negatives.correct, negatives.instructions) << to_json(negatives).dump(1);
}

TEST(Aligner, HeldOutAccuracyAboveBound) {
  Aligner& a = bundled();
  const auto heldout = generate_instructions(corpus(), Split::kHeldOut, 4, {}, lexicon(), 2024, kColorDoor);
  const auto typos = generate_instructions(corpus(), Split::kHeldOut, 4, {.typo_probability = 1.0}, lexicon(), 2025,
                                     kColorDoor);
  for (const auto& [name, set] : {std::pair{"heldout", &heldout}, std::pair{"heldout_typos", &typos}}) {
    const MatchMetrics m = evaluate_matches(a, *set, name);
    EXPECT_GE(m.accuracy, kHeldOutAccuracyBound) << to_json(m).dump(1);
    EXPECT_EQ(m.wrong, 0) << "a wrong route must never be accepted";
  }
}

TEST(Aligner, CheckpointRoundTrip) {
  TempDir dir;
  Aligner& a = bundled();
  a.save_file(dir.file("aligner.ckpt"), a.metadata());
  Aligner b = Aligner::load_file(dir.file("aligner.ckpt"));
  for (const char* text : {"green then blue", "take the red gate", "the blue door after the green door"}) {
    const Match x = a.match(text), y = b.match(text);
    EXPECT_EQ(x.signature, y.signature);
    EXPECT_EQ(x.routes, y.routes);
  }
  EXPECT_EQ(b.centroids(), a.centroids());
  EXPECT_EQ(b.config(), a.config());
  EXPECT_EQ(b.encoder().config(), a.encoder().config());
  ASSERT_TRUE(corpus_of(b));
  EXPECT_EQ(corpus_of(b)->templates.size(), corpus_of(a)->templates.size());
  // A damaged file is a clear error.
  {
    std::fstream f(dir.file("aligner.ckpt"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x5A');
  }
  EXPECT_THROW(Aligner::load_file(dir.file("aligner.ckpt")), Error);
  EXPECT_THROW(Aligner::load_file(dir.file("missing.ckpt")), Error);
}

TEST(Aligner, ShortTrainingIsDeterministicAndLearns) {
  TempDir dir;
  const AlignerTrainConfig train = test::small_aligner_training(8, 2, 3);
  const auto first = train_aligner(corpus(), lexicon(), {}, {}, train, dir.file("a.ckpt"), {}, {}, nullptr);
  const auto second = train_aligner(corpus(), lexicon(), {}, {}, train, dir.file("b.ckpt"), {}, {}, nullptr);
  ASSERT_EQ(first.history.completed_epochs(), 8);
  EXPECT_LT(first.history.epochs.back().train_loss, first.history.epochs.front().train_loss);
  for (size_t e = 0; e < first.history.epochs.size(); ++e) {
    EXPECT_EQ(first.history.epochs[e].train_loss, second.history.epochs[e].train_loss);
  }
  Aligner a = Aligner::load_file(dir.file("a.ckpt")), b = Aligner::load_file(dir.file("b.ckpt"));
  EXPECT_EQ(a.match("green then blue").signature, b.match("green then blue").signature);
  EXPECT_EQ(first.metrics.size(), 5u);
}

// ---------------------------------------------------------------- fuzz

TEST(Fuzz, RandomBytesNeverCrashTheMatcher) {
  Aligner& a = bundled();
  Rng rng(12345);
  const std::string alphabet = "green blue red door then after before first second the and ,.!?";
  for (int k = 0; k < 3000; ++k) {
    std::string text;
    const int length = static_cast<int>(rng.uniform_int(k % 10 == 0 ? 1200 : 80));
    const int mode = k % 3;
    for (int i = 0; i < length; ++i) {
      if (mode == 0)
        text += static_cast<char>(rng.uniform_int(256));  // any byte
      else if (mode == 1)
        text += alphabet[rng.uniform_int(alphabet.size())];  // near-English
      else
        text += rng.bernoulli(0.9) ? alphabet[rng.uniform_int(alphabet.size())]       // mostly English,
                                   : static_cast<char>(0x80 + rng.uniform_int(128));  // some high bytes
    }
    Match m;
    ASSERT_NO_THROW(m = a.match(text)) << printable_text(text);
    EXPECT_NO_THROW(to_json(m, kColorDoor).dump()) << "JSON needs valid UTF-8: " << printable_text(text);
    if (m.accepted) {
      ASSERT_TRUE(m.lateral_targets);
      EXPECT_FALSE(m.routes.empty());
    } else {
      EXPECT_FALSE(m.reason.empty());
    }
  }
  // One megabyte, all zero bytes, and a long valid instruction repeated.
  EXPECT_EQ(a.match(std::string(1 << 20, 'x')).rejection, Rejection::kTooLong);
  EXPECT_EQ(a.match(std::string(64, '\0')).rejection, Rejection::kControlCharacter);
  std::string repeated;
  for (int i = 0; i < 40; ++i) repeated += "green then blue ";
  EXPECT_FALSE(a.match(repeated).accepted);
}

// ---------------------------------------------------------------- route episodes

TEST(RouteEpisodes, NineRoutesWithHeldOutInstructions) {
  const auto episodes = route_episodes(bundled(), 2, 42);
  ASSERT_EQ(episodes.size(), 18u);
  for (size_t i = 0; i < episodes.size(); ++i) {
    const RouteEpisode& e = episodes[i];
    const int r = static_cast<int>(i) / 2;
    EXPECT_EQ(e.spec.instructed_route, r);
    ASSERT_TRUE(e.spec.lateral_targets);
    EXPECT_NEAR((*e.spec.lateral_targets)[0], cd::door_with_color(cd::Wall::kA, cd::route_color_a(r)).x_center,
                kPrototypeTolerance);
    EXPECT_NEAR((*e.spec.lateral_targets)[1], cd::door_with_color(cd::Wall::kB, cd::route_color_b(r)).x_center,
                kPrototypeTolerance);
    EXPECT_EQ(corpus().templates[static_cast<size_t>(e.template_id)].split, Split::kHeldOut);
    EXPECT_TRUE(cd::kStartRegion.contains(e.spec.start.x, e.spec.start.y));
    EXPECT_TRUE(cd::kGoalRegion.contains(e.spec.goal_x, e.spec.goal_y));
  }
  // Same seed, same episodes; other methods see no targets but keep the route.
  const auto again = route_episodes(bundled(), 2, 42);
  EXPECT_EQ(again[5].instruction, episodes[5].instruction);
  const auto plain = specs_for_method(episodes, false);
  EXPECT_FALSE(plain[3].lateral_targets);
  EXPECT_EQ(plain[3].instructed_route, 1);
}

TEST(RouteEpisodes, ConfusionMatrix) {
  std::vector<planner::EpisodeResult> results(4);
  results[0].instructed_route = 1, results[0].route = 1;
  results[1].instructed_route = 1, results[1].route = 4;
  results[2].instructed_route = 8, results[2].route = -1;
  results[3].instructed_route = -1, results[3].route = 2;  // not an instructed episode
  const RouteConfusion c = route_confusion(results, kColorDoor.route_count());
  EXPECT_EQ(c[1][1], 1);
  EXPECT_EQ(c[1][4], 1);
  EXPECT_EQ(c[8][9], 1);
  int total = 0;
  for (const auto& row : c)
    for (int n : row) total += n;
  EXPECT_EQ(total, 3);
  EXPECT_NE(format_confusion(c, kColorDoor).find("none"), std::string::npos);
}

// ---------------------------------------------------------------- planner

planner::PlanningModels tiny_models() {
  planner::PlanningModels m;
  m.world_model = models::WorldModel({.hidden = 8, .latent = 2, .dropout = 0.0f, .features = {}});
  const models::StateInput input;  // the absolute state, not normalised
  m.classifier = models::SafetyClassifier(models::StateLatentNetwork(2, 8, 1, input));
  m.action_decoder = models::ActionDecoder(models::StateLatentNetwork(2, 8, 2, input));
  return m;
}

class LateralTargetProbe : public planner::CemPlanner {
 public:
  explicit LateralTargetProbe(bool stage_from_prediction)
      : CemPlanner("probe", {.stage_from_prediction = stage_from_prediction}, tiny_models()) {}
  using CemPlanner::lateral_target;
};

planner::PlanningProblem problem_at(float y, planner::LateralTargets targets) {
  return {{9.5f, y, 0, 0}, 12.0f, 15.5f, targets};
}

TEST(Planner, StageFromTheAgentsRoom) {
  // Default: the stage is the room the agent is in, whatever the plan's end.
  LateralTargetProbe p(false);
  Rng rng(0);
  p.begin(problem_at(3.0f, {3.5f, 15.5f}), rng);
  EXPECT_EQ(p.lateral_target(9.0f), 3.5f) << "below wall A: door A, even for a plan ending beyond it";
  p.begin(problem_at(9.0f, {3.5f, 15.5f}), rng);
  EXPECT_EQ(p.lateral_target(14.0f), 15.5f);
  p.begin(problem_at(14.0f, {3.5f, 15.5f}), rng);
  EXPECT_EQ(p.lateral_target(15.0f), 12.0f);
}

TEST(Planner, OneDoorTargetUsesTheGoalAfterWallA) {
  const float none = std::nanf("");
  for (bool from_prediction : {false, true}) {
    LateralTargetProbe p(from_prediction);
    Rng rng(0);
    p.begin(problem_at(from_prediction ? 3.0f : 9.0f, {3.5f, none}), rng);
    EXPECT_EQ(p.lateral_target(9.0f), 12.0f) << from_prediction;
    p.begin(problem_at(3.0f, {3.5f, none}), rng);
    EXPECT_EQ(p.lateral_target(3.0f), 3.5f) << from_prediction;
  }
  // SPEC §4 as written: the stage of the predicted end ŷ_H.
  LateralTargetProbe spec(true);
  Rng rng(0);
  spec.begin(problem_at(3.0f, {3.5f, 15.5f}), rng);
  EXPECT_EQ(spec.lateral_target(3.0f), 3.5f);
  EXPECT_EQ(spec.lateral_target(9.0f), 15.5f);
  EXPECT_EQ(spec.lateral_target(14.0f), 12.0f);
  EXPECT_TRUE(planner::method_uses_language("slgp_lang"));
  EXPECT_FALSE(planner::method_uses_language("slgp"));
}

// A CEM planner whose "world model" integrates z as a velocity (p' = p + z,
// no walls), so what the cost prefers is visible in the best plan.
class PointMassPlanner : public planner::CemPlanner {
 public:
  explicit PointMassPlanner(const planner::CemParams& params) : CemPlanner("point_mass", params, tiny_models()) {}

 protected:
  void rollout(Rng&) override {
    rollouts_.setZero();
    for (Eigen::Index i = 0; i < controls_.cols(); ++i) {
      float x = problem_.state.x, y = problem_.state.y;
      rollouts_(0, i) = x;
      rollouts_(1, i) = y;
      for (int t = 0; t < params_.horizon; ++t) {
        x += controls_(2 * t, i);
        y += controls_(2 * t + 1, i);
        rollouts_(4 * (t + 1), i) = x;
        rollouts_(4 * (t + 1) + 1, i) = y;
      }
      min_safety_[static_cast<size_t>(i)] = 1.0f;
    }
  }
};

// The point-mass tests' planner: 400 samples, 40 elites, 8 iterations, no safety term.
planner::CemParams point_mass_params(int horizon) {
  planner::CemParams params;
  params.horizon = horizon;
  params.samples = 400;
  params.elites = 40;
  params.iterations = 8;
  params.safety_weight = 0;
  return params;
}

TEST(Planner, EnteringAnotherDoorsRowCosts) {
  PointMassPlanner p(point_mass_params(4));
  Rng rng(1);
  // Below wall A at x = 9.5, instructed to use the door at x = 3.5: without
  // the entry term the best plan goes straight up (the end-state lateral
  // target alone is met by drifting left after the wall).
  const planner::Plan& plan = p.plan({{9.5f, 5.0f, 0, 0}, 9.5f, 15.5f, planner::LateralTargets{3.5f, 9.5f}}, rng);
  for (Eigen::Index t = 1; t < plan.states.cols(); ++t) {
    const float y0 = plan.states(1, t - 1), y1 = plan.states(1, t);
    if (y0 < cd::kWallARow && y1 >= cd::kWallARow) {
      const float x =
          plan.states(0, t - 1) + (cd::kWallARow - y0) / (y1 - y0) * (plan.states(0, t) - plan.states(0, t - 1));
      EXPECT_LT(std::abs(x - 3.5f), 1.5f) << "the plan enters wall A's row at x = " << x;
    }
  }
  EXPECT_LT(plan.states(0, plan.states.cols() - 1), 9.5f - 1.0f) << "the plan heads for the instructed door";
}

TEST(Planner, APlanThroughAWallCellPaysTheWallWeight) {
  // A point mass that passes through walls, just below wall A's post right of
  // the green door (column 5), instructed through the green door: the route
  // field alone lets the plan cut the post's corner; wall_weight prices every
  // predicted step whose disc overlaps a wall cell, so the plan does not.
  auto overlaps = [](float weight) {
    planner::CemParams params = point_mass_params(10);
    params.prior_std = 0.5f;
    params.route_cost = true;
    params.wall_weight = weight;
    PointMassPlanner p(params);
    Rng rng(3);
    const planner::Plan& plan = p.plan({{5.3f, 5.2f, 0, 0}, 3.5f, 15.5f, planner::LateralTargets{3.5f, 9.5f}}, rng);
    int n = 0;
    for (Eigen::Index t = 1; t < plan.states.cols(); ++t) {
      n += kColorDoor.disc_overlaps_wall(plan.states(0, t), plan.states(1, t)) ? 1 : 0;
    }
    return n;
  };
  EXPECT_GT(overlaps(0.0f), 0) << "the setup must tempt the plan through the corner";
  EXPECT_EQ(overlaps(100.0f), 0);
}

// ---------------------------------------------------------------- the `slgp match` command

TEST(MatchCommand, PrintsAllRoutesAndTheMatch) {
  const auto r = run_slgp("match \"go through the red door then the green door\"");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("matched route 6: the red door at wall A"), std::string::npos) << r.output;
  for (int route = 0; route < 9; ++route) {
    EXPECT_NE(r.output.find(fmt::format("{}  {}, {}", route, cd::color_name(cd::route_color_a(route)),
                                        cd::color_name(cd::route_color_b(route)))),
              std::string::npos)
        << r.output;
  }
}

TEST(MatchCommand, JsonIsTheSameInEveryProcess) {
  const std::string args = "match \"the blue door after the green door\" --json --explain";
  const auto first = run_slgp(args), second = run_slgp(args);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_EQ(first.output, second.output);
  const auto j = nlohmann::json::parse(first.output);
  EXPECT_EQ(j["routes"], nlohmann::json::array({1}));
  EXPECT_EQ(j["scores"].size(), 9u);
  EXPECT_TRUE(j["accepted"].get<bool>());
  EXPECT_FALSE(j["features"].empty());
}

TEST(MatchCommand, RejectionExitsWithThreeAndNamesTheReason) {
  const auto r = run_slgp("match \"go through the purple door then the blue door\"");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("rejected (unknown_color)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nearest candidates"), std::string::npos) << r.output;
  const auto missing = run_slgp("match");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
}

TEST(MatchCommand, BadBytesFromStandardInput) {
  TempDir dir;
  Rng rng(4);
  const std::vector<std::string> inputs = {std::string(1 << 20, 'a'), std::string("\xFF\xFE green", 8),
                                           std::string("green\0blue", 10), ""};
  for (size_t k = 0; k < inputs.size() + 3; ++k) {
    std::string bytes;
    if (k < inputs.size()) {
      bytes = inputs[k];
    } else {
      for (int i = 0; i < 300; ++i) bytes += static_cast<char>(rng.uniform_int(256));
    }
    const std::string file = dir.file("input.bin");
    std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    const auto r = run_slgp("match - --json < '" + file + "'");
    EXPECT_EQ(r.exit_code, 3) << k << ": " << r.output.substr(0, 300);
    EXPECT_TRUE(nlohmann::json::accept(r.output)) << k << ": " << r.output.substr(0, 300);
  }
}

}  // namespace
}  // namespace slgp::language
