; Three cities, seven packages, four goals, written for these tests in the style of the IPC-2000 instances.
(define (problem logistics-3-7)
  (:domain logistics)
  (:objects apn1 - airplane apt3 apt2 apt1 - airport pos3 pos2 pos1 - location
            cit3 cit2 cit1 - city tru3 tru2 tru1 - truck
            obj32 obj31 obj22 obj21 obj13 obj12 obj11 - package)
  (:init (at apn1 apt1) (at tru1 pos1) (at tru2 apt2) (at tru3 pos3)
         (at obj11 pos1) (at obj12 apt1) (at obj13 pos1) (at obj21 pos2) (at obj22 apt2)
         (at obj31 pos3) (at obj32 apt3)
         (in-city pos1 cit1) (in-city apt1 cit1) (in-city pos2 cit2) (in-city apt2 cit2)
         (in-city pos3 cit3) (in-city apt3 cit3))
  (:goal (and (at obj11 apt2) (at obj21 pos1) (at obj31 apt1) (at obj32 pos2))))
