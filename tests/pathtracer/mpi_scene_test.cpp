// Every shipped scene (pathtracer/scenes/*.json) rendered over MPI ranks with work_stealing and
// adaptive, with both integrators, has the bits of its serial render by the scalar kernel.
// Registered at 1, 2, 3 and 4 ranks.

#include <filesystem>
#include <string>
#include <vector>

#include <boost/mpi/communicator.hpp>
#include <gtest/gtest.h>
#include <pt/checksum.hpp>
#include <pt/render.hpp>
#include <pt/scene_file.hpp>

#include <wq/mpi_transport.hpp>
#include <wq/options.hpp>
#include <wq/testing.hpp>

#include "distributed.hpp"
#include "shared_transport.hpp"

#ifndef PT_SCENES_DIR
#error "PT_SCENES_DIR must name pathtracer/scenes"
#endif

namespace {

const std::vector<std::string> kSceneNames = {"cornell", "sky",  "nightsky", "island", "vista",
                                              "overlap", "wada", "wada2",    "forest", "shapes"};

TEST(MpiScene, every_shipped_scene_gives_the_serial_image_with_work_stealing_and_adaptive) {
    const boost::mpi::communicator world;
    wq::MpiTransport& transport = wq::test::shared_transport();
    for (const std::string& name : kSceneNames) {
        // Every rank reads the file, as the program does.
        const pt::Scene scene = pt::load_scene(std::filesystem::path(PT_SCENES_DIR) / (name + ".json"));
        for (const pt::Integrator integrator : {pt::Integrator::path, pt::Integrator::nee}) {
            pt::RenderSettings settings{32, 24, 4};
            settings.integrator = integrator;
            std::string serial;
            if (world.rank() == 0) {
                pt::RenderSettings scalar = settings;
                scalar.kernel = pt::Kernel::scalar;
                serial = pt::to_hex(pt::checksum(pt::render(scene, scalar, 1)));
            }
            for (const std::string strategy : {"work_stealing", "adaptive"}) {
                std::string what = name + (integrator == pt::Integrator::nee ? " nee " : " path ");
                what += strategy + ", " + std::to_string(world.size()) + " rank(s)";
                wq::Options options;
                options.strategy = strategy;
                wq::RunReport report;
                const auto image =
                    pt::app::render_distributed(transport, scene, settings, options, {}, 1, report);
                if (world.rank() == 0) {
                    // No ASSERT: returning early on one rank would leave the others in the next render.
                    EXPECT_TRUE(image.has_value()) << what;
                    if (image) {
                        EXPECT_EQ(pt::to_hex(pt::checksum(*image)), serial) << what;
                    }
                } else {
                    EXPECT_FALSE(image.has_value()) << what;
                }
            }
        }
    }
}

}  // namespace
