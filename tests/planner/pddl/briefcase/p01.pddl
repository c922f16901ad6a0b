; Written for these tests: fetch the book from the park, take the dictionary to the office,
; leave the paycheck at home; the goal mixes negation, disjunction and existential quantifiers.
(define (problem briefcase-errands)
  (:domain briefcase)
  (:objects home office park - location dict paycheck book - portable)
  (:init (is-at home) (at dict home) (at paycheck home) (at book park) (in paycheck))
  (:goal (and (at dict office) (not (in paycheck)) (at paycheck home)
              (or (at book home) (at book office))
              (exists (?l - location) (and (is-at ?l) (not (= ?l park)))))))
