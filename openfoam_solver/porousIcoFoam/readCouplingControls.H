// Coupled-mode settings: system/controlDict
//
//     coupling
//     {
//         mode        none | fifo;      // default none
//         input       "<path>";         // FIFO the solver reads INPUT/END frames from
//         output      "<path>";         // FIFO the solver writes MESH/OUTPUT frames to
//         logInterval 1;                // print the step log every N coupled steps (default 1)
//         spinWait    0;                // seconds to poll the input FIFO for the next frame
//                                       // before blocking (default 0: block at once)
//     }
//
// Relative paths are relative to the case folder. The option -fifo <dir> selects fifo mode with
// <dir>/input and <dir>/output and overrides the dictionary.

bool coupledMode = false;
fileName couplingInput;
fileName couplingOutput;
label couplingLogInterval = 1;
scalar couplingSpinWait = 0;
{
    const dictionary& cDict = runTime.controlDict().subOrEmptyDict("coupling");
    const word mode = cDict.getOrDefault<word>("mode", "none");
    couplingLogInterval = cDict.getOrDefault<label>("logInterval", 1);
    couplingSpinWait = cDict.getOrDefault<scalar>("spinWait", 0);
    if (!(couplingSpinWait >= 0 && couplingSpinWait <= 1))
    {
        FatalIOErrorInFunction(cDict)
            << "coupling spinWait " << couplingSpinWait << " is not in [0, 1] s"
            << exit(FatalIOError);
    }
    if (mode == "fifo")
    {
        coupledMode = true;
        couplingInput = cDict.get<fileName>("input");
        couplingOutput = cDict.get<fileName>("output");
    }
    else if (mode != "none")
    {
        FatalIOErrorInFunction(cDict)
            << "coupling mode " << mode << " is not one of: none fifo"
            << exit(FatalIOError);
    }
    fileName fifoDir;
    if (args.readIfPresent("fifo", fifoDir))
    {
        coupledMode = true;
        couplingInput = fifoDir/"input";
        couplingOutput = fifoDir/"output";
    }
    if (coupledMode)
    {
        couplingInput.expand();
        couplingOutput.expand();
        if (!couplingInput.isAbsolute()) couplingInput = runTime.path()/couplingInput;
        if (!couplingOutput.isAbsolute()) couplingOutput = runTime.path()/couplingOutput;
        if (couplingLogInterval < 1) couplingLogInterval = 1;
        Info<< "Coupled mode (fifo): input " << couplingInput
            << ", output " << couplingOutput << nl << endl;
    }
}
