; Eight blocks, written for these tests in the style of the IPC-2000 instances.
(define (problem blocks-8-0)
  (:domain blocks)
  (:objects a b c d e f g h)
  (:init (clear b) (clear e) (clear h) (ontable c) (ontable g) (ontable h) (on b a) (on a d)
         (on d c) (on e f) (on f g) (handempty))
  (:goal (and (on d g) (on g a) (on a h) (on c b) (on b e) (on e f))))
