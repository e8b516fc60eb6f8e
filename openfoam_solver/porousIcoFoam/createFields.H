// Fields and run-time options of porousIcoFoam (see porousIcoFoam.C for the equations).
//
// constant/transportProperties:
//     nu               [m2/s]  kinematic viscosity mu/rho_f
//     dragTreatment    implicit | explicit      (default implicit)
//         implicit: fvm::Sp(Ksl, U) on the matrix diagonal and Ksl*Up on the right
//                   (SPEC section 1.6 implementation option)
//         explicit: Ksl*(Up - U_old) on the right, the dissertation's form (App. 3.A)
//     ddtCorr          yes | no                 (default no; cellGradient coupling only)
//         adds interpolate(n*rAU)*fvc::ddtCorr(n, U, phi) to the predicted flux
//         (the Rhie-Chow-type ddtPhiCorr of SPEC section 2.3, off unless asked for)
//     pressureVelocityCoupling  faceFlux | cellGradient   (default faceFlux, see pEqn.H)
//         faceFlux: harmonic face conductance of n^2 rAU, flux from interpolate(HbyA/(n rAU)),
//                   U = reconstruct(phi)/n (no odd-even mode where n varies between cells)
//         cellGradient: the source's icoFoam form, U = HbyA - rAU n grad(p)
//     superficialInlets { <patch> (ux uy uz); ... }   (default none)
//         prescribed superficial velocity u* [m/s] on fixedValue U patches: every step
//         U_b = u*/n_b with n_b the patch value of n (zeroGradient there: the cell's n), so
//         the face flux n_b U_b . Sf is u* . Sf
//     artificialViscosity                       (SPEC section 1.8)
//     {
//         type   none | implicitLaplacian | explicit;   (default none)
//         c      0.04;
//         scale  constant | absDivU;                     (implicitLaplacian only)
//             implicitLaplacian, constant: extra term -fvm::laplacian(c, U), c in m2/s
//             implicitLaplacian, absDivU:  extra term -fvm::laplacian(c*|div U|, U), c in m2,
//                       div U evaluated from the velocity at the start of the step
//             explicit: Stone & Norman tensor, extra term +fvc::div(Qart) on the left with
//                       Qart = c (div U0) [grad U0 - (div U0) I/3] where div U0 < 0, else 0,
//                       U0 the velocity at the start of the step, c = l2 in m2 (Eq. 6.36)
//     }
//
// Time folder fields (all read, all written at write times):
//     U     [m/s]     interstitial fluid velocity
//     p     [m2/s2]   kinematic excess pressure p/rho_f
//     n     [-]       porosity at the end of the step (n_new)
//     nOld  [-]       porosity at the start of the step (n_old)
//     Ksl   [1/s]     momentum exchange coefficient per unit fluid mass, beta/rho_f
//     Up    [m/s]     cell mean particle velocity
//     phi   [m3/s]    superficial face flux (n U)_f . S_f (computed when absent)
//     gradp [m/s2]    cell-centred pressure gradient of the coupling (couplingGradient.H:
//                     Gauss, face pressures of flux continuity in faceFlux), written for
//                     post-processing and coupling

Info<< "Reading transportProperties\n" << endl;

IOdictionary transportProperties
(
    IOobject
    (
        "transportProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    )
);

dimensionedScalar nu("nu", dimViscosity, transportProperties);

const word dragTreatment
(
    transportProperties.getOrDefault<word>("dragTreatment", "implicit")
);
if (dragTreatment != "implicit" && dragTreatment != "explicit")
{
    FatalIOErrorInFunction(transportProperties)
        << "dragTreatment " << dragTreatment
        << " is not one of: implicit explicit" << exit(FatalIOError);
}
const bool implicitDrag = (dragTreatment == "implicit");

const bool ddtCorrOn = transportProperties.getOrDefault<bool>("ddtCorr", false);

const word pressureVelocityCoupling
(
    transportProperties.getOrDefault<word>("pressureVelocityCoupling", "faceFlux")
);
if (pressureVelocityCoupling != "faceFlux" && pressureVelocityCoupling != "cellGradient")
{
    FatalIOErrorInFunction(transportProperties)
        << "pressureVelocityCoupling " << pressureVelocityCoupling
        << " is not one of: faceFlux cellGradient" << exit(FatalIOError);
}
const bool faceFluxCoupling = (pressureVelocityCoupling == "faceFlux");

word artViscType("none");
word artViscScale("constant");
scalar artViscC = 0;
if (transportProperties.found("artificialViscosity"))
{
    const dictionary& avDict = transportProperties.subDict("artificialViscosity");
    artViscType = avDict.getOrDefault<word>("type", "none");
    if (artViscType == "explicit")
    {
        artViscC = avDict.get<scalar>("c");
        if (artViscC < 0)
        {
            FatalIOErrorInFunction(avDict)
                << "artificialViscosity c must be >= 0, got " << artViscC
                << exit(FatalIOError);
        }
    }
    else if (artViscType == "implicitLaplacian")
    {
        artViscC = avDict.get<scalar>("c");
        artViscScale = avDict.getOrDefault<word>("scale", "constant");
        if (artViscScale != "constant" && artViscScale != "absDivU")
        {
            FatalIOErrorInFunction(avDict)
                << "artificialViscosity scale " << artViscScale
                << " is not one of: constant absDivU" << exit(FatalIOError);
        }
        if (artViscC < 0)
        {
            FatalIOErrorInFunction(avDict)
                << "artificialViscosity c must be >= 0, got " << artViscC
                << exit(FatalIOError);
        }
    }
    else if (artViscType != "none")
    {
        FatalIOErrorInFunction(avDict)
            << "artificialViscosity type " << artViscType
            << " is not one of: none implicitLaplacian explicit" << exit(FatalIOError);
    }
}
const bool artViscOn = (artViscType == "implicitLaplacian");
const bool artViscExplicit = (artViscType == "explicit");

Info<< "    nu = " << nu.value() << " m2/s, drag " << dragTreatment
    << ", ddtCorr " << (ddtCorrOn ? "on" : "off")
    << ", pressure-velocity coupling " << pressureVelocityCoupling
    << ", artificial viscosity " << artViscType;
if (artViscOn)
{
    Info<< " (c = " << artViscC << ", scale " << artViscScale << ")";
}
else if (artViscExplicit)
{
    Info<< " (l2 = " << artViscC << " m2)";
}
Info<< nl << endl;

#define PIF_READ_FIELD(Type, name)                                            \
    Info<< "Reading field " #name "\n" << endl;                               \
    Type name                                                                 \
    (                                                                         \
        IOobject                                                              \
        (                                                                     \
            #name,                                                            \
            runTime.timeName(),                                               \
            mesh,                                                             \
            IOobject::MUST_READ,                                              \
            IOobject::AUTO_WRITE                                              \
        ),                                                                    \
        mesh                                                                  \
    );

PIF_READ_FIELD(volScalarField, p)
PIF_READ_FIELD(volVectorField, U)
PIF_READ_FIELD(volScalarField, n)
PIF_READ_FIELD(volScalarField, nOld)
PIF_READ_FIELD(volScalarField, Ksl)
PIF_READ_FIELD(volVectorField, Up)

#undef PIF_READ_FIELD

// Dimension checks up front, so that a wrong header gives a clear message.
if (!n.dimensions().dimensionless() || !nOld.dimensions().dimensionless())
{
    FatalErrorInFunction << "n and nOld must be dimensionless" << exit(FatalError);
}
if (Ksl.dimensions() != dimless/dimTime)
{
    FatalErrorInFunction
        << "Ksl must have dimensions [0 0 -1 0 0 0 0] (1/s), got " << Ksl.dimensions()
        << exit(FatalError);
}
if (Up.dimensions() != dimVelocity || U.dimensions() != dimVelocity)
{
    FatalErrorInFunction << "U and Up must have dimensions of velocity" << exit(FatalError);
}

// Superficial inlets: patch ids and u* [m/s].
labelList superficialInletPatches;
List<vector> superficialInletValues;
if (transportProperties.found("superficialInlets"))
{
    const dictionary& siDict = transportProperties.subDict("superficialInlets");
    for (const word& name : siDict.toc())
    {
        const label patchi = mesh.boundaryMesh().findPatchID(name);
        if (patchi < 0)
        {
            FatalIOErrorInFunction(siDict)
                << "superficialInlets: no patch " << name << exit(FatalIOError);
        }
        if (!U.boundaryField()[patchi].fixesValue())
        {
            FatalIOErrorInFunction(siDict)
                << "superficialInlets: U on patch " << name << " is not a fixed-value condition"
                << exit(FatalIOError);
        }
        superficialInletPatches.append(patchi);
        superficialInletValues.append(siDict.get<vector>(name));
        Info<< "    superficial inlet " << name << ": u* = " << superficialInletValues.last()
            << " m/s" << nl;
    }
}

// The initial flux of a superficial inlet is u* . Sf as well.
forAll(superficialInletPatches, i)
{
    const label patchi = superficialInletPatches[i];
    const scalarField& nb = n.boundaryField()[patchi];
    U.boundaryFieldRef()[patchi] == vectorField(nb.size(), superficialInletValues[i])/nb;
}

Info<< "Reading/calculating superficial face flux phi\n" << endl;
surfaceScalarField phi
(
    IOobject
    (
        "phi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    fvc::flux(n*U)
);

volVectorField gradp
(
    IOobject
    (
        "gradp",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    fvc::grad(p)
);

label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, mesh.solutionDict().subDict("PISO"), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());

// Diagnostics of the last step (also sent in the OUTPUT frame of the coupled mode).
scalar sumLocalContErr = 0;
scalar globalContErr = 0;
scalar maxCourant = 0;
