// What the edit model keeps, and for how long: evaluated frames and prepared insertion targets
// within their byte budgets (least recently used first, an evicted frame coming back the same),
// and the undo history within its bound, as a saved session copies it.
#include <gtest/gtest.h>

#include "edit_model_fixtures.h"
#include "stsculpt/edit/edit_model.h"
#include "stsculpt/error.h"
#include "test_meshes.h"

using namespace stsculpt;
using namespace stsculpt::test::edit_model;

TEST(EditModel, EvaluatedFramesStayWithinTheirBudgetAndAnEvictedFrameComesBackTheSame)
{
    const auto clip = bump_clip(6);
    FrameStore store("plane", flat_sequence(10));
    const std::size_t frame_bytes = store.frame(0)->mesh->memory_bytes();
    const std::size_t budget = 3 * frame_bytes + frame_bytes / 2;  // three frames fit, not four
    EditModel model(store, EditModelOptions{.edited_frame_budget_bytes = budget});
    PasteParameters p = at_base(*clip, 2);  // frames 2-7 are edited
    model.add(paste_of(clip, p));

    // Reference: the same edit in a model whose budget keeps every frame.
    EditModel unbounded(store);
    unbounded.add(paste_of(clip, p));
    std::vector<std::vector<Vec3f>> expected;
    for (std::size_t t = 0; t < 10; ++t) expected.push_back(unbounded.frame(t)->positions);

    for (int pass = 0; pass < 2; ++pass)
        for (std::size_t t = 0; t < 10; ++t) {
            EXPECT_TRUE(model.frame(t)->positions == expected[t]) << "pass " << pass << ", frame " << t;
            EXPECT_LE(model.stats().edited_frame_bytes, budget) << "pass " << pass << ", frame " << t;
            EXPECT_GT(model.stats().edited_frame_bytes, 0u);
        }
    // Three frames stay, so the second pass evaluates every frame again: 20 evaluations.
    EXPECT_EQ(model.stats().evaluations, 20u);
    EXPECT_EQ(model.stats().cache_hits, 0u);
    EXPECT_EQ(model.frame(9).get(), model.frame(9).get());  // the last ones read are still held
    EXPECT_EQ(model.stats().cache_hits, 2u);

    // A frame no edit changes is the input's own mesh, not a copy.
    EXPECT_EQ(model.frame(0).get(), store.frame(0)->mesh.get());
    EXPECT_NE(model.frame(4).get(), store.frame(4)->mesh.get());

    // A smaller budget applies at once; a frame larger than the budget is still answered (and held
    // alone until the next one).
    model.set_memory_budgets(frame_bytes, std::size_t{1} << 20);
    EXPECT_LE(model.stats().edited_frame_bytes, frame_bytes);
    model.set_memory_budgets(1, std::size_t{1} << 20);
    EXPECT_TRUE(model.frame(5)->positions == expected[5]);
    EXPECT_EQ(model.stats().edited_frame_bytes, model.frame(5)->memory_bytes());
}

TEST(EditModel, AMovedPasteReusesThePreparedTargetAndGivesTheFrameEvaluatedFromScratch)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(1));
    EditModel model(store);
    PasteParameters a, b;
    a.position = clip->base;
    b.position = clip->base + Vec3f{0.2f, 0.1f, 0};
    model.add(paste_of(clip, a));
    model.add(paste_of(clip, b));  // overlapping, so both insertions run on the reused target
    model.frame(0);
    EXPECT_EQ(model.stats().targets_prepared, 1u);

    PasteParameters moved = a;
    moved.position += Vec3f{0.07f, -0.05f, 0};  // a gizmo drag
    model.replace(0, paste_of(clip, moved));
    const std::vector<Vec3f> reused = model.frame(0)->positions;
    EXPECT_EQ(model.stats().targets_prepared, 1u);
    EXPECT_EQ(model.stats().targets_reused, 1u);

    EditModel fresh(store);
    fresh.add(paste_of(clip, moved));
    fresh.add(paste_of(clip, b));
    EXPECT_TRUE(fresh.frame(0)->positions == reused);
    EXPECT_GT(max_difference(*model.frame(0), test::flat_grid(n, size)), 0.1f);
}

TEST(EditModel, ACutOrANewInputFrameInvalidatesThePreparedTarget)
{
    const auto clip = bump_clip(1);
    FrameStore store("plane", flat_sequence(1));
    EditModel model(store);
    PasteParameters p = at_base(*clip);
    model.add(paste_of(clip, p));
    const std::vector<Vec3f> pasted = model.frame(0)->positions;

    // A closed cut of the first rows deletes vertices: the paste must land on the cut frame.
    CutEdit cut;
    CutEdit::Part part{0, true, {}};
    for (std::uint32_t v = 0; v < std::uint32_t(3 * n); ++v) part.vertices.push_back(v);
    cut.parts = {part};
    model.add(cut);
    const std::vector<Vec3f> cut_and_pasted = model.frame(0)->positions;
    EXPECT_EQ(model.stats().targets_prepared, 2u);
    EXPECT_EQ(cut_and_pasted.size(), std::size_t(n * n - 3 * n));
    EditModel fresh(store);
    fresh.add(paste_of(clip, p));
    fresh.add(cut);
    EXPECT_TRUE(fresh.frame(0)->positions == cut_and_pasted);

    model.undo();
    EXPECT_TRUE(model.frame(0)->positions == pasted);
    EXPECT_EQ(model.stats().targets_prepared, 3u);

    // A new input geometry (the store's revision moves on): prepared again from the new frame.
    store.replace_frame(0, test::grid(n, size, [](float x, float) { return 0.05f * x; }));
    model.replace(0, paste_of(clip, p));  // drops the evaluated frame
    const std::vector<Vec3f> on_new_input = model.frame(0)->positions;
    EXPECT_EQ(model.stats().targets_prepared, 4u);
    EditModel on_new_store(store);
    on_new_store.add(paste_of(clip, p));
    EXPECT_TRUE(on_new_store.frame(0)->positions == on_new_input);
}

TEST(EditModel, PreparedTargetsOverTheBudgetAreDroppedLeastRecentlyUsedFirst)
{
    const auto clip = bump_clip(2);
    FrameStore store("plane", flat_sequence(2));
    EditModel model(store, {.prepared_target_budget_bytes = 1});  // room for the last one only
    PasteParameters p = at_base(*clip);
    model.add(paste_of(clip, p));
    model.frame(0);
    model.frame(1);
    EXPECT_EQ(model.stats().targets_prepared, 2u);
    p.position += Vec3f{0.05f, 0, 0};
    model.replace(0, paste_of(clip, p));
    model.frame(1);
    EXPECT_EQ(model.stats().targets_reused, 1u);
    model.frame(0);
    EXPECT_EQ(model.stats().targets_prepared, 3u);
}

TEST(EditModelHistory, AModelMadeFromAnotherOnesHistoryHasItsFramesRevisionAndUndoSteps)
{
    const auto clip = bump_clip(3);
    FrameStore store("plane", flat_sequence(10));
    EditModel model(store);
    PasteParameters p;
    p.start_frame = 2;
    model.add(paste_of(clip, p), "paste at 2");
    p.start_frame = 5;
    model.add(paste_of(clip, p), "paste at 5");
    p.position = {0.2f, 0.1f, 0};
    model.replace(1, paste_of(clip, p), "move the second");
    model.add(CutEdit{{{3, false, {0, 1, 2, 81, 82, 83}}}, "cut", "cut1"}, "cut");
    model.remove(0, "delete the first");
    model.undo();  // a redoable change stays in the history

    EditModel again(store, model.history_state());
    EXPECT_EQ(again.revision(), model.revision());
    EXPECT_EQ(again.history(), model.history());
    EXPECT_EQ(again.history_position(), model.history_position());
    ASSERT_EQ(again.edits().size(), model.edits().size());
    for (std::size_t t = 0; t < 10; ++t) EXPECT_TRUE(same_positions(*again.frame(t), *model.frame(t))) << t;
    // The same steps back and forth give the same frames and revisions.
    for (EditModel* m : {&model, &again}) {
        m->redo();
        m->undo();
        m->undo();
        m->undo();
    }
    EXPECT_EQ(again.revision(), model.revision());
    for (std::size_t t = 0; t < 10; ++t) EXPECT_TRUE(same_positions(*again.frame(t), *model.frame(t))) << t;
    // Back to the two pastes as first made: the cut's add and the move are undone.
    EXPECT_EQ(again.edits().size(), 2u);
    EXPECT_TRUE(std::get<PasteEdit>(again.edits()[1]).parameters.position == Vec3f{});
}

TEST(EditModelHistory, TheBoundFoldsTheOldestChangesIntoTheBaseSeveralAtOnce)
{
    const auto clip = bump_clip(2);
    FrameStore store("plane", flat_sequence(8));
    EditModel model(store, EditModelOptions{.history_limit = 5, .history_fold = 2});
    for (int k = 0; k < 5; ++k) {
        PasteParameters p;
        p.start_frame = float(k);
        model.add(paste_of(clip, p), "paste " + std::to_string(k));
    }
    EXPECT_EQ(model.changes().size(), 5u);
    EXPECT_EQ(model.history_first(), 0u);
    model.add(paste_of(clip, {}), "paste 5");  // the sixth change: the two oldest are folded
    EXPECT_EQ(model.changes().size(), 4u);
    EXPECT_EQ(model.history_first(), 2u);
    EXPECT_EQ(model.history_base().size(), 2u);
    EXPECT_EQ(model.history().front().description, "paste 2");
    EXPECT_EQ(model.edits().size(), 6u);
    for (int k = 0; k < 4; ++k) model.undo();
    EXPECT_FALSE(model.can_undo());
    EXPECT_EQ(model.edits().size(), 2u);  // the folded pastes stay

    EditModel again(store, model.history_state(), EditModelOptions{.history_limit = 5, .history_fold = 2});
    EXPECT_EQ(again.edits().size(), 2u);
    EXPECT_EQ(again.history_first(), 2u);
    for (int k = 0; k < 4; ++k) again.redo();
    EXPECT_EQ(again.edits().size(), 6u);
}

TEST(EditModelHistory, AHistoryThatDoesNotHoldTogetherIsRefused)
{
    const auto clip = bump_clip(2);
    FrameStore store("plane", flat_sequence(4));
    const auto add = [&](std::size_t index) { return EditChange{EditChange::Kind::add, index, std::nullopt, paste_of(clip)}; };
    EditHistory h;
    h.changes = {add(0), add(1)};
    h.entries = {{"a", 1}, {"b", 2}};
    h.position = 2;
    h.revision = 2;
    EXPECT_NO_THROW(EditModel(store, h));
    EditHistory past_end = h;
    past_end.changes[1] = add(2);  // adds at 2 to a stack of one
    EXPECT_THROW(EditModel(store, past_end), UsageError);
    EditHistory unmatched = h;
    unmatched.entries.pop_back();
    EXPECT_THROW(EditModel(store, unmatched), UsageError);
    EditHistory beyond = h;
    beyond.position = 3;
    EXPECT_THROW(EditModel(store, beyond), UsageError);
    EditHistory removes_nothing = h;
    removes_nothing.changes.push_back({EditChange::Kind::remove, 5, paste_of(clip), std::nullopt});
    removes_nothing.entries.push_back({"c", 3});
    EXPECT_THROW(EditModel(store, removes_nothing), UsageError);
    EditHistory no_clip = h;
    no_clip.changes[0].after = PasteEdit{};
    EXPECT_THROW(EditModel(store, no_clip), UsageError);
}
