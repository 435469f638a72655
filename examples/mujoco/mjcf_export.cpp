// mjcf_export [--seed S] [--out FILE]: MJCF of the plant model (nominal, or randomised by seed)
// written by sim::write_mjcf; with MuJoCo, the file is loaded back as a check.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "aeromanip/sim/mjcf.hpp"
#include "aeromanip/sim/plant.hpp"
#ifdef AEROMANIP_WITH_MUJOCO
#include "mujoco_plant.hpp"
#endif

int main(int argc, char** argv) {
  using namespace aeromanip::sim;
  long seed = -1;
  std::string out = "aeromanip.xml";
  CLI::App app{
      "mjcf_export: MJCF of the plant model (nominal, or randomised by --seed) for "
      "MuJoCo's viewer; with MuJoCo, the file is loaded back as a check"};
  app.add_option("--seed", seed, "randomise the platform with this seed (default: nominal)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", out, "output file")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  PlantParams<double, 3> pp;
  if (const char* err = pp.validate()) {
    std::fprintf(stderr, "invalid parameters: %s\n", err);
    return 1;
  }
  Plant<double, 3> plant(pp);
  if (seed >= 0) {
    plant.reset(static_cast<std::uint64_t>(seed));
  } else {
    PlantState<double, 3> x;
    x.p_WB.z() = 1.0;
    plant.reset_nominal(x);
  }
  const std::string xml = write_mjcf(plant.platform(), plant.model());
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", out.c_str());
    return 1;
  }
  std::fputs(xml.c_str(), f);
  std::fclose(f);
  std::printf("wrote %s (%zu bytes)\n", out.c_str(), xml.size());
#ifdef AEROMANIP_WITH_MUJOCO
  std::string error;
  mjModel* m = aeromanip::mujoco_adapter::load_mjcf_string(xml, error);
  if (!m) {
    std::fprintf(stderr, "MuJoCo rejected the model: %s\n", error.c_str());
    return 1;
  }
  std::printf("MuJoCo: nbody %d, nq %d, nv %d, total mass %.6f kg, timestep %.6g s\n", m->nbody,
              m->nq, m->nv, mj_getTotalmass(m), m->opt.timestep);
  mj_deleteModel(m);
#endif
  return 0;
}
