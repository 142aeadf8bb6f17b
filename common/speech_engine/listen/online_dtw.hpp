#pragma once
// Dynamic time warping of a known reference (rows) onto frames that arrive one by one
// (columns), decided with a fixed lag: when column j arrives, the cheapest path from the start
// to column j is traced back `hold` columns, and its cells in column j - hold are fixed. The
// costs run from the very start, so every choice weighs all the evidence so far: a path that
// went astray (a stretch of the reference that happened to resemble the incoming frames better
// than the right one) is left as soon as the right one is cheaper again. Earlier attempts that
// solved each window afresh from the last fixed cell could not: once 300 ms off, the right
// rows were out of the window's reach, and the path never came back. Fixed cells never move:
// where the path traced back lies before the rows already fixed, the fixed path holds its row
// until the traced path passes it again; where it has jumped ahead, the fixed path follows at
// most max_rows_per_column rows of speech a column (pause rows freely), as any path may.
//
// Rows: a band from `reach` rows before the lower of the previous column's cheapest row and
// the last fixed row to `reach` rows past the higher, so that the cost per column stays
// bounded however long the reference, and the fixed path's neighbourhood is never dropped.
//
// Step pattern: asymmetric. Each column costs its one cell's distance, so every path to a
// column weighs the same and paths to different rows compare as they are (with symmetric steps
// an open end must divide by the path's length, which favours a path racing through a stretch
// of cheap reference rows). From one column to the next the path moves 0 to
// `max_rows_per_column` rows:
//   - one row (the same tempo) costs nothing extra;
//   - none (the incoming audio slower) costs `hold_cost`, except on a pause row of the
//     reference in a silent column: the incoming speaker pausing longer, or where the
//     reference does not (the caller's pause rows include optional pauses between words);
//   - k > 1 (faster) costs (k - 1) * `skip_cost`;
//   - across the reference's pause rows the path moves freely within one column: a pause
//     the reference makes and the incoming speaker does not (or shorter).
// Other silences of the reference (a stop's closure) get no such freedom: an incoming pause
// held on a closure's row instead of at the word boundary was the commonest large error.
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <vector>

namespace avspeech {

class OnlineDtw {
 public:
  struct Options {
    int hold = 0;    // columns past a column before its cells are fixed
    int reach = 0;   // rows either side of the previous column's cheapest that are costed
    int max_rows_per_column = 2;
    float hold_cost = 0;  // for a column that stays on the row of the one before
    float skip_cost = 0;  // for each row more than one that a column moves on
  };
  struct Cell {
    int row = 0, column = 0;
    float distance = 0;   // the cell's own distance
    bool passed = false;  // a row the column moved over (its distance not counted)
  };

  // `reference`: rows x dimension features; distances are Euclidean. `reference_pause`: per
  // row, whether it is (or may be) a pause.
  // `alternate`: empty, or a second reference of the same rows (the same text in another
  // voice), which compare_with() may choose for the columns to come.
  OnlineDtw(std::vector<float> reference, std::vector<bool> reference_pause, std::size_t dimension, Options options,
            std::vector<float> alternate = {});

  // The next column's features (dimension of them), and whether it is silence.
  void add(std::span<const float> column, bool silent);
  // Which reference the columns from now on are compared with (the alternate only if given):
  // the path's costs so far stay as they are.
  enum class Compare { reference, alternate };
  void compare_with(Compare c) { compare_ = c; }
  // Fixes the rest of the path, ending at the reference's last row if it is within reach (no
  // more columns come).
  void finish();

  int rows() const { return rows_; }
  int columns() const { return columns_added_; }
  // Appends the cells fixed since the last call. The fixed path, in order: every column from 0
  // to the last fixed one has at least one cell, the rows a column moves over included
  // (`passed`), so rows never decrease and each cell is one row or one column (or both) past
  // the one before.
  void take_fixed(std::vector<Cell>& out);
  // The last cell fixed, if any.
  const std::optional<Cell>& last_fixed() const { return last_; }
  bool finished() const { return finished_; }

  // The mean distance of the fixed path's cells, one per column.
  double mean_distance() const { return counted_ == 0 ? 0.0 : distance_sum_ / static_cast<double>(counted_); }
  // Over the fixed columns that are not silent: the path cells' mean distance against the
  // mean distance of each column's nearest row within the band (the same speech warped onto
  // its transcript stays near its nearest rows; other words, forced through the reference in
  // order, do not), and how many such columns there were.
  double speech_contrast() const { return nearest_sum_ > 0 ? speech_distance_sum_ / nearest_sum_ : 0.0; }
  std::uint64_t speech_columns() const { return speech_columns_; }
  // Columns where the path traced back disagreed with what was fixed before (behind it,
  // leaving it from behind, or ahead of it by more than max_rows_per_column rows of speech):
  // other words make the cheapest path wander.
  std::uint64_t disagreements() const { return disagreements_; }

  // The number of cell costs computed so far (for the CPU figures).
  std::uint64_t cells_computed() const { return cells_; }

 private:
  struct Column {
    int first_row = 0;
    std::vector<float> cost;      // from first_row on; infinite where unreachable
    std::vector<float> distance;
    std::vector<int> from;        // the row in the column before
    int best = 0;                 // the cheapest row
    bool silent = false;
    float nearest = 0;            // the least distance of the rows costed
    float cell_distance(int row) const { return distance[static_cast<std::size_t>(row - first_row)]; }
  };
  float distance(int row, std::span<const float> features) const;
  // Traces the path back from `row` of the newest column and fixes its cells in the oldest
  // column kept (all kept columns when `all`).
  void fix_oldest(int row, bool all);
  void fix_column(int column, int row, int from, float distance);
  void count_column(const Column& column, float distance);

  std::vector<float> reference_;
  std::vector<float> alternate_;
  Compare compare_ = Compare::reference;
  std::vector<bool> reference_pause_;
  std::size_t dimension_;
  Options options_;
  int rows_ = 0;
  std::deque<Column> columns_;  // the newest hold + 1 columns
  int columns_added_ = 0;
  std::vector<Cell> fixed_;  // not yet taken
  std::optional<Cell> last_;
  double distance_sum_ = 0;
  std::uint64_t counted_ = 0;
  double speech_distance_sum_ = 0, nearest_sum_ = 0;
  std::uint64_t speech_columns_ = 0;
  std::uint64_t disagreements_ = 0;
  bool finished_ = false;
  std::uint64_t cells_ = 0;
};

}  // namespace avspeech
