#pragma once
// Readers whose points come out transformed: z into the horizontal unit (a CRS whose vertical unit
// differs), or into a local metric frame (geographic and geocentric CRSs, geo/LocalFrame.h). The
// header's bounds and units say what the points are then.

#include "cloud/io/Reader.h"
#include "geo/LocalFrame.h"

#include <filesystem>
#include <memory>
#include <string>

namespace pcvr::cloud {

/** The factor that moves z of a CRS with these metres per horizontal and per vertical unit into
 *  the horizontal unit (vertical / horizontal), or 1 when they agree to 1e-4 or one is unknown
 *  (0). A rig scales every axis alike, so heights in another unit would look that many times too
 *  tall or flat. */
double zScaleFor(double horizontalM, double verticalM);

/** Says once per name, at info level, that name's heights (verticalM metres a unit) are moved
 *  into its horizontal unit (horizontalM) by zScale. */
void logZScaled(const std::string& name, double horizontalM, double verticalM, double zScale);

/** A reader whose z comes out times zScale (positions and the header's bounds); its header's
 *  vertical unit is then the horizontal one, and units.zScaled says the factor applied. */
std::unique_ptr<PointReader> withZScaled(std::unique_ptr<PointReader> reader, double zScale);

/** openReader, with z moved into the horizontal unit (withZScaled, said once per file at info
 *  level) where the file's CRS gives its heights in another length unit: the file as pcvr views
 *  and stores it. Geographic and geocentric files come as they are (their frame does that). */
Result<std::unique_ptr<PointReader>> openInHorizontalUnits(const std::filesystem::path& file);
/** The same over any bytes (openReader of a ByteSource: LAS and LAZ). */
Result<std::unique_ptr<PointReader>> openInHorizontalUnits(std::shared_ptr<const ByteSource> bytes);

/** A reader whose points come out in a local frame (positions and the header's bounds, its
 *  units then metres); a point PROJ cannot transform fails the read (BadInput naming file). The
 *  reader keeps its own copy of the frame. */
std::unique_ptr<PointReader> inLocalFrame(std::unique_ptr<PointReader> reader,
                                          const geo::LocalFrame& frame, const std::string& file);

}  // namespace pcvr::cloud
