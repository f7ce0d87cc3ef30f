/* ----------------------------------------------------------------------
   designer: two-stage elastic-plastic hysteresis normal contact model.

   Thieleke & Bonten, Polymers 2021, 13(10), 1540, doi:10.3390/polym13101540, §4, as
   formalised in docs/physics.md §4 of designer. The reference implementation, against
   which this model is tested, is designer/contact/TwoStageHysteresis.cpp.

   loading envelope   F = k11 d                  (d <= d12 = F12/k11)
                      F = F12 + k12 (d - d12)    beyond
   unloading from dmax (Fmax = envelope(dmax)):
                      F = Fmax - k21 (dmax - d)  while F >= F12
                      F = F12 - k22 (da - d)     below (da: upper branch meets F12)
                      one k22 branch if Fmax <= F12
   with k12 = r k11, k21 = k12/e^2, k22 = k11/e^2 (restitution exactly e), F >= 0, no
   viscous damping, history (dmax) reset when the contact opens.

   Per type pair (fix property/global ... peratomtypepair n ...):
     twoStageK11   k11, N/m         twoStageRatio  r = k12/k11
     twoStageF12   F12, N           coefficientRestitution  e
   With "explicitUnloading on" (for experiments) k21 and k22 are given instead of e:
     twoStageK21   k21, N/m (>= k12)   twoStageK22   k22, N/m (>= k11)
   With "kneeGuardFrom N" a contact whose overlap passes the knee (d > d12) from time step N on
   stops the run with an ERROR: for runs whose time step resolves only the springs below the
   knee (k11, k22); the steps before N (placing and settling particles) are not guarded.
   Usage: pair_style gran model two_stage/hysteresis tangential history [explicitUnloading on]
          [kneeGuardFrom N]
------------------------------------------------------------------------- */

#ifdef NORMAL_MODEL
NORMAL_MODEL(TWO_STAGE_HYSTERESIS,two_stage/hysteresis,20)
#else
#ifndef NORMAL_MODEL_TWO_STAGE_HYSTERESIS_H_
#define NORMAL_MODEL_TWO_STAGE_HYSTERESIS_H_

#include "contact_models.h"
#include "normal_model_base.h"
#include "global_properties.h"
#include "atom.h"
#include "error.h"
#include "force.h"
#include "neighbor.h"
#include "update.h"
#include "comm.h"
#include <cmath>

namespace MODEL_PARAMS
{
  // inline, not static: pair and wall instances share one registry that compares these
  // function pointers (docs: ENGINE.md).
  inline MatrixProperty* createTwoStageK11(PropertyRegistry & registry, const char * caller, bool sanity_checks)
  {
    return createPerTypePairProperty(registry, "twoStageK11", caller, sanity_checks, 0., 1e300);
  }
  inline MatrixProperty* createTwoStageRatio(PropertyRegistry & registry, const char * caller, bool sanity_checks)
  {
    return createPerTypePairProperty(registry, "twoStageRatio", caller, sanity_checks, 0., 1e300);
  }
  inline MatrixProperty* createTwoStageF12(PropertyRegistry & registry, const char * caller, bool sanity_checks)
  {
    return createPerTypePairProperty(registry, "twoStageF12", caller, sanity_checks, 0., 1e300);
  }
  inline MatrixProperty* createTwoStageK21(PropertyRegistry & registry, const char * caller, bool sanity_checks)
  {
    return createPerTypePairProperty(registry, "twoStageK21", caller, sanity_checks, 0., 1e300);
  }
  inline MatrixProperty* createTwoStageK22(PropertyRegistry & registry, const char * caller, bool sanity_checks)
  {
    return createPerTypePairProperty(registry, "twoStageK22", caller, sanity_checks, 0., 1e300);
  }
}

namespace LIGGGHTS {
namespace ContactModels
{
  template<>
  class NormalModel<TWO_STAGE_HYSTERESIS> : public NormalModelBase
  {
  public:
    NormalModel(LAMMPS * lmp, IContactHistorySetup * hsetup, class ContactModelBase *) :
      NormalModelBase(lmp, hsetup, NULL),
      k11(NULL), ratio(NULL), f12(NULL), coeffRest(NULL), k21(NULL), k22(NULL), explicit_unloading(false),
      knee_guard_from(-1.)
    {
      // "0": a sign flag, not an initial value; the history starts at 0.
      history_offset = hsetup->add_history_value("deltaMax", "0");
    }

    inline void registerSettings(Settings & settings)
    {
      settings.registerOnOff("explicitUnloading", explicit_unloading, false);
      settings.registerDoubleSetting("kneeGuardFrom", knee_guard_from, -1.);
    }
    inline void postSettings(IContactHistorySetup *, ContactModelBase *) {}

    inline void connectToProperties(PropertyRegistry & registry)
    {
      registry.registerProperty("twoStageK11", &MODEL_PARAMS::createTwoStageK11);
      registry.registerProperty("twoStageRatio", &MODEL_PARAMS::createTwoStageRatio);
      registry.registerProperty("twoStageF12", &MODEL_PARAMS::createTwoStageF12);
      registry.connect("twoStageK11", k11, "model two_stage/hysteresis");
      registry.connect("twoStageRatio", ratio, "model two_stage/hysteresis");
      registry.connect("twoStageF12", f12, "model two_stage/hysteresis");
      if (explicit_unloading) {
        registry.registerProperty("twoStageK21", &MODEL_PARAMS::createTwoStageK21);
        registry.registerProperty("twoStageK22", &MODEL_PARAMS::createTwoStageK22);
        registry.connect("twoStageK21", k21, "model two_stage/hysteresis explicitUnloading");
        registry.connect("twoStageK22", k22, "model two_stage/hysteresis explicitUnloading");
      } else {
        registry.registerProperty("coeffRest", &MODEL_PARAMS::createCoeffRest);
        registry.connect("coeffRest", coeffRest, "model two_stage/hysteresis");
      }

      const int max_type = registry.max_type();
      for (int i = 1; i <= max_type; i++)
        for (int j = 1; j <= max_type; j++) {
          char message[256];
          if (!(k11[i][j] > 0.) || !(ratio[i][j] > 0.) || !(f12[i][j] > 0.)) {
            snprintf(message, sizeof message,
                     "model two_stage/hysteresis: types %d-%d: twoStageK11 (%g N/m), twoStageRatio (%g) and "
                     "twoStageF12 (%g N) must be > 0", i, j, k11[i][j], ratio[i][j], f12[i][j]);
            error->all(FLERR, message);
          }
          if (explicit_unloading) {
            // Unloading softer than loading would return more energy than it took.
            const double k12 = ratio[i][j] * k11[i][j];
            if (!(k21[i][j] >= k12) || !(k22[i][j] >= k11[i][j])) {
              snprintf(message, sizeof message,
                       "model two_stage/hysteresis: types %d-%d: need twoStageK21 (%g N/m) >= k12 = "
                       "twoStageRatio x twoStageK11 (%g N/m) and twoStageK22 (%g N/m) >= twoStageK11 (%g N/m)",
                       i, j, k21[i][j], k12, k22[i][j], k11[i][j]);
              error->all(FLERR, message);
            }
          } else if (!(coeffRest[i][j] > 0.) || coeffRest[i][j] > 1.) {
            snprintf(message, sizeof message,
                     "model two_stage/hysteresis: types %d-%d: coefficientRestitution (%g) must be in (0, 1]",
                     i, j, coeffRest[i][j]);
            error->all(FLERR, message);
          }
        }
      if (force->cg_active())
        error->cg(FLERR, "model two_stage/hysteresis");
      // surfacesClose (which resets the history) is only called for a contact distance
      // factor > 1.
      neighbor->register_contact_dist_factor(1.01);
    }

    inline double stressStrainExponent() { return 1.; }

    inline void surfacesIntersect(SurfacesIntersectData & sidata, ForceData & i_forces, ForceData & j_forces)
    {
      const int itype = sidata.itype;
      const int jtype = sidata.jtype;
      const double deltan = sidata.deltan;
      const double k_11 = k11[itype][jtype];
      const double k_12 = ratio[itype][jtype] * k_11;
      const double e2 = explicit_unloading ? 1. : coeffRest[itype][jtype] * coeffRest[itype][jtype];
      const double k_21 = explicit_unloading ? k21[itype][jtype] : k_12 / e2;
      const double k_22 = explicit_unloading ? k22[itype][jtype] : k_11 / e2;
      const double f_12 = f12[itype][jtype];

      if (sidata.contact_flags) *sidata.contact_flags |= CONTACT_NORMAL_MODEL;
      double * const history = &sidata.contact_history[history_offset];
      // The history advances only in real force passes (not in neighbour or energy passes).
      if (sidata.computeflag && sidata.shearupdate && deltan > history[0]) history[0] = deltan;

      const double d12 = f_12 / k_11;
      const bool knee_guard = knee_guard_from >= 0. && update->ntimestep >= knee_guard_from;
      // Under the guard no contact of this run has passed the knee, so a largest overlap
      // beyond it is inherited from a softer law or from the unguarded pre-fill: the contact
      // starts again on the loading envelope at its current overlap.
      if (knee_guard && history[0] > d12 && deltan <= d12 && sidata.computeflag && sidata.shearupdate)
        history[0] = deltan;
      const double deltaMax = deltan > history[0] ? deltan : history[0];
      if (knee_guard && deltaMax > d12 && sidata.computeflag && sidata.shearupdate) {
        char message[256];
        snprintf(message, sizeof message,
                 "model two_stage/hysteresis kneeGuard: a contact (types %d-%d) passed the knee: overlap %g m > "
                 "F12/k11 = %g m, force above F12 = %g N, and the time step resolves only k11 and k22",
                 itype, jtype, deltaMax, d12, f_12);
        // The log is flushed first: error->one aborts MPI, which loses buffered output.
        if (logfile) {
          fprintf(logfile, "ERROR on proc %d: %s\n", comm->me, message);
          fflush(logfile);
        }
        error->one(FLERR, message);
      }
      const double envelope_at_max = deltaMax <= d12 ? k_11 * deltaMax : f_12 + k_12 * (deltaMax - d12);
      double fn, slope;  // slope: the stiffness of the branch the contact is on
      if (deltan >= deltaMax) {
        fn = envelope_at_max;
        slope = deltaMax <= d12 ? k_11 : k_12;
      } else if (envelope_at_max <= f_12) {
        fn = envelope_at_max - k_22 * (deltaMax - deltan);
        slope = k_22;
      } else {
        const double upper = envelope_at_max - k_21 * (deltaMax - deltan);
        if (upper >= f_12) {
          fn = upper;
          slope = k_21;
        } else {
          const double delta_a = deltaMax - (envelope_at_max - f_12) / k_21;
          fn = f_12 - k_22 * (delta_a - deltan);
          slope = k_22;
        }
      }
      if (fn < 0.) fn = 0.;  // never attractive

      // Tangential and rolling models read kn, kt, gamman, gammat, with no damping (the
      // hysteresis is the dissipation). kn is the loading branch's stiffness and k21 on
      // unloading; under the knee guard, whose step resolves only k11 and k22, it is the
      // stiffness of the branch the contact is on.
      sidata.Fn = fn;
      sidata.kn = knee_guard_from >= 0. ? slope : (deltan >= deltaMax ? (deltaMax <= d12 ? k_11 : k_12) : k_21);
      sidata.kt = sidata.kn;
      sidata.gamman = 0.;
      sidata.gammat = 0.;

      const double Fn = sidata.is_wall ? fn * sidata.area_ratio : fn;
      i_forces.delta_F[0] += Fn * sidata.en[0];
      i_forces.delta_F[1] += Fn * sidata.en[1];
      i_forces.delta_F[2] += Fn * sidata.en[2];
      if (!sidata.is_wall) {
        j_forces.delta_F[0] -= Fn * sidata.en[0];
        j_forces.delta_F[1] -= Fn * sidata.en[1];
        j_forces.delta_F[2] -= Fn * sidata.en[2];
      }
#ifdef NONSPHERICAL_ACTIVE_FLAG
      // For non-spherical particles the normal force acts at the contact point, not
      // through the centre: add its torque.
      if (sidata.is_non_spherical) {
        const double force_i[3] = { Fn * sidata.en[0], Fn * sidata.en[1], Fn * sidata.en[2] };
        add_torque(sidata.contact_point, atom->x[sidata.i], force_i, i_forces.delta_torque);
        if (!sidata.is_wall) {
          const double force_j[3] = { -force_i[0], -force_i[1], -force_i[2] };
          add_torque(sidata.contact_point, atom->x[sidata.j], force_j, j_forces.delta_torque);
        }
      }
#endif
    }

    inline void surfacesClose(SurfacesCloseData & scdata, ForceData &, ForceData &)
    {
      if (scdata.contact_flags) *scdata.contact_flags &= ~CONTACT_NORMAL_MODEL;
      // Separated: no plastic memory into the next contact.
      scdata.contact_history[history_offset] = 0.0;
    }

    void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {}
    void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

  protected:
    // torque += (contact point - centre) x force
    static inline void add_torque(const double * contact, const double * centre, const double * force,
                                  double * torque)
    {
      double arm[3], moment[3];
      vectorSubtract3D(contact, centre, arm);
      vectorCross3D(arm, force, moment);
      torque[0] += moment[0];
      torque[1] += moment[1];
      torque[2] += moment[2];
    }

    double ** k11;
    double ** ratio;
    double ** f12;
    double ** coeffRest;
    double ** k21;
    double ** k22;
    bool explicit_unloading;
    double knee_guard_from;  // time step from which the guard holds; < 0: never
    int history_offset;
  };
}
}

#endif // NORMAL_MODEL_TWO_STAGE_HYSTERESIS_H_
#endif
