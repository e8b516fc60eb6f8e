/*---------------------------------------------------------------------------*\
Application
    porousIcoFoam

Description
    icoFoam (OpenFOAM v1912) extended to the volume-averaged equations of a fluid flowing
    through a granular porous medium, as used by yadefoam (SPEC.md sections 1.2, 1.3, 2.3):

        continuity  dn/dt + div(n U) = 0                                  (Eq. 3.1 / 6.1)
        momentum    d(n U)/dt + div(n U U) - div(nu grad U) [- div(nuArt grad U)]
                        [+ div(Qart)] = -n grad(p) + Ksl (Up - U)         (Eq. 3.2 / 6.2)

    U   interstitial velocity [m/s], p kinematic excess pressure p/rho_f [m2/s2],
    n   porosity [-] (nOld: its value at the start of the step),
    Ksl momentum exchange coefficient beta/rho_f [1/s] (SPEC 1.4, evaluated by the caller),
    Up  cell mean particle velocity [m/s]. phi is the superficial face flux (n U)_f . S_f.
    There is no gravity term: p is the excess pore pressure (SPEC 1.3).

    Solved with PISO as in icoFoam (UEqn.H, pEqn.H), the pressure equation with the source
    (n - nOld)/dt, in one of two pressure-velocity couplings: faceFlux (default; harmonic face
    conductance 1/interpolate(1/(n^2 rAU)), the time derivative carried by the old face flux,
    U = reconstruct(phi)/n; no odd-even mode where n varies between cells) or cellGradient
    (the source's form: interpolate(n^2 rAU), U = HbyA - rAU n grad(p)); the same
    discretisation as the native solver src/cfd/piso.rs. Superficial inlets get
    U_b = u* / n_b (flux u* . Sf). The cell pressure gradient sent to the coupling is a Gauss
    gradient whose face pressures are those of flux continuity in faceFlux (couplingGradient.H).
    Options are read from
    constant/transportProperties (see createFields.H). The convection scheme is chosen in
    system/fvSchemes (div(phi,U): Gauss upwind as in the dissertation, or Gauss linear).

    Stand-alone mode: n, nOld, Ksl, Up come from the start time folder and stay fixed; after
    the first step nOld is set to n (the porosity does not change any more).

    Coupled mode (coupling { mode fifo; ... } in system/controlDict, or -fifo <dir>): the
    solver sends a MESH frame, then per step reads n, nOld, Ksl, Up, time and dt from an INPUT
    frame, runs one PISO step and sends U, p, grad(p) in an OUTPUT frame, until an END frame
    (FRAMES.md, fifoChannel.H, coupledLoop.H).

    The unmodified icoFoam is the special case n = nOld = 1, Ksl = 0.

\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "zeroGradientFvPatchFields.H"
#include "pisoControl.H"
#include "fifoChannel.H"
#include "fieldFrames.H"
#include "parallelExchange.H"

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

int main(int argc, char *argv[])
{
    argList::addNote
    (
        "Transient PISO solver for incompressible laminar flow through a porous"
        " medium of porosity n with interphase drag Ksl (Up - U)."
    );
    argList::addOption
    (
        "fifo",
        "dir",
        "Coupled mode: read INPUT/END frames from <dir>/input and write MESH/OUTPUT frames"
        " to <dir>/output (two existing FIFOs; see FRAMES.md)"
    );

    #include "addCheckCaseOptions.H"
    #include "setRootCaseLists.H"
    #include "createTime.H"
    #include "createMesh.H"

    pisoControl piso(mesh);

    #include "createFields.H"

    #include "readCouplingControls.H"

    if (coupledMode)
    {
        #include "coupledLoop.H"
    }
    else
    {
        Info<< "\nStarting time loop\n" << endl;

        while (runTime.loop())
        {
            Info<< "Time = " << runTime.timeName() << nl << endl;

            #include "porousStep.H"

            // The porosity is constant in stand-alone runs after the first step.
            nOld == n;

            runTime.write();

            runTime.printExecutionTime(Info);
        }
    }

    Info<< "End\n" << endl;

    return 0;
}


// ************************************************************************* //
