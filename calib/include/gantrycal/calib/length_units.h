#pragma once
// The length units a touched base position is mistakenly written in, in a dataset that is in
// millimetres: one table for every check that names them (the dataset reader's contact and check
// lists, the fixed sensor's contacts against the markers the sensor sees).

namespace gantrycal::calib {

struct ForeignLengthUnit {
  const char* name;    ///< as the message says it: "metres"
  double mm_per_unit;  ///< what to multiply a value in it by for millimetres
};

/// Metres, centimetres and inches: a distance in them reads 1000, 10 or 25.4 times too short as
/// millimetres -- ratios far from 1 (a print scale, touch noise) and from each other, so a
/// window of +-30 % about each names at most one.
inline constexpr ForeignLengthUnit kForeignLengthUnits[] = {{"metres", 1000.0}, {"centimetres", 10.0}, {"inches", 25.4}};

}  // namespace gantrycal::calib
